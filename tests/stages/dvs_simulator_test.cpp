// The DVS simulator: reproducible from the seed; as light falls, fewer signal events and a
// larger noise fraction, across the four light levels; a static camera sees only noise; signal
// events lie on the scene's moving edges; bad settings are refused.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "stages/dvs_simulator.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

SimulatorConfig small(double lux) {
  SimulatorConfig c;
  c.geometry = {96, 72};
  c.lux = lux;
  c.duration_s = 0.5;
  c.frame_rate_hz = 10;
  c.seed = 3;
  return c;
}

EventChunk run(const SimulatorConfig& c, std::size_t* frame_count = nullptr, DvsSimulator** keep = nullptr) {
  static thread_local std::unique_ptr<DvsSimulator> last;
  last = std::make_unique<DvsSimulator>(c);
  EventChunk all, chunk;
  std::vector<ApsFrame> frames;
  while (last->next(chunk, frames)) all.append(chunk);
  if (frame_count) *frame_count = frames.size();
  if (keep) *keep = last.get();
  return all;
}

std::size_t real_count(const EventChunk& c) {
  std::size_t n = 0;
  for (auto l : c.labels) n += l == kReal;
  return n;
}

TEST(DvsSimulator, SameSeedSameStreamAndTimeOrder) {
  std::size_t frames = 0;
  const EventChunk a = run(small(300), &frames), b = run(small(300));
  ASSERT_GT(a.size(), 1000u);
  EXPECT_EQ(a.events, b.events);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(frames, 5u);  // 10 Hz for 0.5 s
  EXPECT_TRUE(std::is_sorted(a.events.begin(), a.events.end(), [](const Event& x, const Event& y) { return x.t < y.t; }));
  SimulatorConfig other = small(300);
  other.seed = 4;
  EXPECT_NE(run(other).events, a.events);
}

TEST(DvsSimulator, LessLightFewerSignalEventsAndMoreNoise) {
  double last_signal = 1e18, last_noise_fraction = -1;
  for (const double lux : {750.0, 300.0, 5.0, 0.15}) {
    const EventChunk c = run(small(lux));
    const auto real = static_cast<double>(real_count(c));
    const double noise_fraction = 1.0 - real / static_cast<double>(c.size());
    EXPECT_LT(real, last_signal) << lux << " lux";
    EXPECT_GT(noise_fraction, last_noise_fraction) << lux << " lux";
    last_signal = real;
    last_noise_fraction = noise_fraction;
  }
  EXPECT_GT(last_noise_fraction, 0.8);  // moonlight: mostly noise
}

TEST(DvsSimulator, StaticCameraSeesOnlyNoise) {
  SimulatorConfig c = small(750);
  c.motion = Motion::static_camera;
  const EventChunk events = run(c);
  EXPECT_GT(events.size(), 0u);
  EXPECT_EQ(real_count(events), 0u);
}

// Against the scene: a signal event's place on the texture, when it fired, is within 2 pixels
// of a reflectance edge.
TEST(DvsSimulator, SignalEventsLieOnTheMovingEdges) {
  DvsSimulator* sim = nullptr;
  const EventChunk c = run(small(750), nullptr, &sim);
  const Texture& tex = sim->texture();
  std::size_t real = 0, on_edge = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.labels[i] != kReal) continue;
    ++real;
    double ox, oy;
    sim->offset_at(static_cast<double>(c.events[i].t), ox, oy);
    const int sx = static_cast<int>(std::lround(c.events[i].x + ox)), sy = static_cast<int>(std::lround(c.events[i].y + oy));
    float lo = 1, hi = 0;
    for (int y = std::max(0, sy - 2); y <= std::min(tex.height - 1, sy + 2); ++y)
      for (int x = std::max(0, sx - 2); x <= std::min(tex.width - 1, sx + 2); ++x) {
        lo = std::min(lo, tex.at(x, y));
        hi = std::max(hi, tex.at(x, y));
      }
    on_edge += hi - lo > 0.02f;
  }
  ASSERT_GT(real, 1000u);
  EXPECT_GT(static_cast<double>(on_edge) / static_cast<double>(real), 0.97);
}

TEST(DvsSimulator, RefusesUnknownLightAndTooSmallTextures) {
  for (const double lux : {0.0, -1.0, 0.05, 5000.0, std::nan("")}) EXPECT_THROW(light_level(lux), std::invalid_argument) << lux;
  EXPECT_THROW(DvsSimulator(small(0.01)), std::invalid_argument);
  EXPECT_THROW(DvsSimulator(small(750), procedural_texture(50, 50, 1)), std::invalid_argument);
  SimulatorConfig c = small(750);
  c.duration_s = 0;
  EXPECT_THROW(DvsSimulator{c}, std::invalid_argument);
}

TEST(DvsSimulator, CommandWritesTheSameBytesAndItsFrames) {
  test::ScratchDir dir;
  const std::string args = " --light 5 --duration 0.2 --geometry 64x48 --frame-rate 20 --seed 7";
  ASSERT_EQ(test::run_cli("simulate " + dir.file("a.h5") + args), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // in another second: no wall-clock stamp may differ
  ASSERT_EQ(test::run_cli("simulate " + dir.file("b.h5") + args), 0);
  EXPECT_EQ(test::read_bytes(dir.file("a.h5")), test::read_bytes(dir.file("b.h5")));
  std::ifstream index(dir.file("a.h5.frames/index.csv"));
  std::string line;
  int lines = 0;
  while (std::getline(index, line)) ++lines;
  EXPECT_EQ(lines, 1 + 4);  // header + 20 Hz for 0.2 s
  EXPECT_EQ(test::read_bytes(dir.file("a.h5.frames/000003.png")).substr(1, 3), "PNG");
  EXPECT_NE(test::run_cli("simulate " + dir.file("c.h5") + " --light 0"), 0);
  EXPECT_NE(test::run_cli("simulate " + dir.file("d.aedat4")), 0);  // no labels in AEDAT 4.0
  EXPECT_NE(test::run_cli("simulate " + dir.file("e.h5") + " --texture " + dir.file("a.h5")), 0);  // not a recording with frames
}

// Clutter: more shapes cover more of the ground; 1 is the procedural scene as before.
TEST(DvsSimulator, ClutterSetsHowMuchOfTheSceneTheShapesCover) {
  const auto covered = [](double clutter) {
    const Texture t = procedural_texture(200, 150, 5, clutter);
    std::size_t n = 0;
    for (const float r : t.reflectance) n += r != 0.45f;
    return static_cast<double>(n) / static_cast<double>(t.reflectance.size());
  };
  EXPECT_LT(covered(0.3), covered(1.0));
  EXPECT_LT(covered(1.0), covered(3.0));
  EXPECT_EQ(procedural_texture(200, 150, 5).reflectance, procedural_texture(200, 150, 5, 1.0).reflectance);
  EXPECT_THROW(procedural_texture(200, 150, 5, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace evd
