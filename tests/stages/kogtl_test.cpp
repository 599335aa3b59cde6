// KoGTL: ICP undoes a small shift between events and frame edges, events within B of an edge are
// real and the rest noise, one label per event in input order; on a simulation it agrees with
// the truth in good light; missing or mis-sized frames are refused.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include <evdenoise/reader.hpp>
#include "stages/dvs_simulator.hpp"
#include "stages/kogtl.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

const Geometry kG{80, 60};

ApsFrame square_frame(std::int64_t t) {
  ApsFrame f;
  f.t = t;
  f.width = kG.width;
  f.height = kG.height;
  f.pixels.assign(static_cast<std::size_t>(kG.width * kG.height), 20);
  for (int y = 20; y < 40; ++y)
    for (int x = 30; x < 55; ++x) f.pixels[static_cast<std::size_t>(y * kG.width + x)] = 230;
  return f;
}

// Events along the square's outline, shifted by (dx, dy), and noise in the empty top-left area.
EventChunk shifted_outline(int dx, int dy, std::vector<bool>& is_edge) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> side(0, 3), along(0, 19), nx(0, 20), ny(0, 12);
  EventChunk c;
  for (int i = 0; i < 3000; ++i) {
    const bool noise = i % 4 == 3;
    int x, y;
    if (noise) {
      x = nx(rng);
      y = ny(rng);
    } else {
      const int s = side(rng), k = along(rng);
      x = s == 0 ? 30 + k : s == 1 ? 54 : s == 2 ? 30 + k : 30;
      y = s == 0 ? 20 : s == 1 ? 20 + k : s == 2 ? 39 : 20 + k;
      x += dx;
      y += dy;
    }
    c.events.push_back(Event{1000 + i * 10, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), 1});
    is_edge.push_back(!noise);
  }
  return c;
}

double agreement(const EventChunk& in, const EventChunk& out, const std::vector<bool>& is_edge) {
  EXPECT_EQ(out.size(), in.size());
  std::size_t agree = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out.events[i], in.events[i]) << i;
    agree += (out.labels[i] == kReal) == is_edge[i];
  }
  return static_cast<double>(agree) / static_cast<double>(out.size());
}

TEST(Kogtl, IcpUndoesAShiftAndTheBandDecides) {
  std::vector<bool> is_edge;
  const EventChunk in = shifted_outline(3, -2, is_edge);
  KogtlConfig fit;
  KogtlLabeller labeller(kG, {square_frame(0), square_frame(20'000)}, fit);
  EventChunk out;
  for (std::size_t i = 0; i < in.size(); i += 500) {  // in pieces, across the frame interval
    EventChunk part;
    part.events.assign(in.events.begin() + static_cast<long>(i), in.events.begin() + static_cast<long>(std::min(in.size(), i + 500)));
    labeller.label(part, out);
  }
  labeller.finish(out);
  EXPECT_GT(agreement(in, out, is_edge), 0.97);
  EXPECT_EQ(labeller.stats().intervals, 2u);
  EXPECT_EQ(labeller.stats().fitted, 2u);
  // Without the fit, a 3 px shift puts much of the outline outside B = 2.
  KogtlConfig no_fit;
  no_fit.icp_iterations = 0;
  KogtlLabeller plain(kG, {square_frame(0)}, no_fit);
  EventChunk unfitted;
  plain.label(in, unfitted);
  plain.finish(unfitted);
  EXPECT_LT(agreement(in, unfitted, is_edge), 0.85);
}

TEST(Kogtl, AgreesWithTheSimulatorInGoodLight) {
  SimulatorConfig c;
  c.geometry = {96, 72};
  c.duration_s = 0.4;
  c.frame_rate_hz = 25;
  DvsSimulator sim(c);
  EventChunk all, chunk;
  std::vector<ApsFrame> frames;
  while (sim.next(chunk, frames)) all.append(chunk);
  KogtlLabeller labeller(c.geometry, frames, KogtlConfig{});
  EventChunk out;
  labeller.label(all, out);
  labeller.finish(out);
  ASSERT_EQ(out.size(), all.size());
  std::size_t tp = 0, fp = 0, fn = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    tp += out.labels[i] == kReal && all.labels[i] == kReal;
    fp += out.labels[i] == kReal && all.labels[i] != kReal;
    fn += out.labels[i] != kReal && all.labels[i] == kReal;
  }
  EXPECT_GT(static_cast<double>(tp) / static_cast<double>(tp + fp), 0.95);  // precision of real
  EXPECT_GT(static_cast<double>(tp) / static_cast<double>(tp + fn), 0.9);   // recall of real
}

TEST(Kogtl, RefusesMissingOrMisSizedFrames) {
  EXPECT_THROW(KogtlLabeller(kG, {}, KogtlConfig{}), std::invalid_argument);
  ApsFrame small = square_frame(0);
  small.width = 40;
  EXPECT_THROW(KogtlLabeller(kG, {small}, KogtlConfig{}), std::invalid_argument);
}

TEST(Kogtl, CommandOnRealRecordingsWithFramesAndWithout) {
  EVD_REQUIRE_SHARED(demo, "emlb-demo-davis346/demo-01.aedat4");
  test::ScratchDir dir;
  ASSERT_EQ(test::run_cli("label kogtl " + demo + " " + dir.file("k.h5")), 0);
  const EventChunk labelled = read_all(dir.file("k.h5")), original = read_all(demo);
  ASSERT_TRUE(labelled.has_labels());
  EXPECT_EQ(labelled.events, original.events);
  std::size_t real = 0;
  for (auto l : labelled.labels) real += l == kReal;
  EXPECT_GT(real, labelled.size() / 10);
  EXPECT_LT(real, labelled.size());
  EXPECT_NE(test::run_cli("label kogtl " + dir.file("k.h5") + " " + dir.file("x.h5")), 0);  // HDF5 without frames
}

}  // namespace
}  // namespace evd
