// Dataset building: balanced choice by seed, each sample's graph equal to the brute-force local
// volume over the whole stream, its noise rate the stream's there, an 80/20 split per class, and
// the graph-sample file read back exactly; a file that is not one is refused with its name; tag
// weights give every tag the same total, or an emphasised one its factor times that.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "io/graph_dataset.hpp"
#include "stages/graph_builder.hpp"
#include "stages/graph_sampling.hpp"
#include "stages/noise_rate.hpp"
#include "stages/pixel_activity.hpp"
#include "stages/support_counts.hpp"
#include "tests/stages/brute_force.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

TEST(GraphSampling, BalancedChoiceBySeed) {
  std::vector<std::uint8_t> labels(1000, kNoise);
  for (std::size_t i = 0; i < 1000; i += 5) labels[i] = kReal;  // 200 real, 800 noise
  const auto a = choose_balanced(labels, 50, 1), b = choose_balanced(labels, 50, 1), c = choose_balanced(labels, 50, 2);
  ASSERT_EQ(a.size(), 100u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_TRUE(std::is_sorted(a.begin(), a.end()));
  std::size_t real = 0;
  for (auto i : a) real += labels[i] == kReal;
  EXPECT_EQ(real, 50u);
  EXPECT_EQ(choose_balanced(labels, 500, 1).size(), 400u);  // capped by the 200 real events
  // A share of the noise from marked events (a hot pixel's), the rest from the others.
  std::vector<std::uint8_t> marked(1000, 0);
  for (std::size_t i = 1; i < 1000; i += 20) marked[i] = 1;  // 50 marked noise events
  const auto shared = choose_balanced(labels, 100, 1, marked, 0.3);
  ASSERT_EQ(shared.size(), 200u);
  std::size_t from_marked = 0, shared_real = 0;
  for (auto i : shared) from_marked += marked[i], shared_real += labels[i] == kReal;
  EXPECT_EQ(from_marked, 30u);
  EXPECT_EQ(shared_real, 100u);
  EXPECT_EQ(choose_balanced(labels, 100, 1, marked, 0.0), choose_balanced(labels, 100, 1));
  const auto all_marked = choose_balanced(labels, 100, 1, marked, 1.0);  // no more than there are
  from_marked = 0;
  for (auto i : all_marked) from_marked += marked[i];
  EXPECT_EQ(from_marked, 50u);
  EXPECT_EQ(all_marked.size(), 200u);
}

TEST(GraphSampling, GraphsEqualTheBruteForceVolumeAndTheFileRoundTrips) {
  const Geometry g{40, 30};
  test::ScratchDir dir;
  EventChunk stream;
  stream.events = test::crowded_stream(g, 3000, 12);
  for (std::size_t i = 0; i < stream.size(); ++i) stream.labels.push_back(i % 3 == 0 ? kReal : kNoise);
  test::write_events(dir.file("s.h5"), stream, g);
  const Window w{2, 3000, 10};
  const auto chosen = choose_balanced(stream.labels, 200, 9);
  GraphSamples samples;
  samples.L = w.L;
  samples.T_us = w.T_us;
  samples.N_max = w.N_max;
  auto reader = open_reader(dir.file("s.h5"));
  const SupportCountParams support{1, {300, 3000}};
  append_graph_samples(*reader, chosen, w, 0, 0.8, 9, samples, NoiseRateParams{}, support);
  samples.scenes.push_back({dir.file("s.h5"), "test"});
  ASSERT_EQ(samples.size(), 400u);
  std::size_t train_real = 0, train_noise = 0;
  for (std::size_t s = 0; s < samples.size(); ++s) {
    const std::size_t i = samples.event_index[s];
    EXPECT_EQ(samples.label[s], stream.labels[i]);
    GraphBatch ref;
    ref.reset(w.N_max, 1);
    GraphBuilder(w).append(ref, stream.events[i], test::brute_force_neighbours(stream.events, i, w));
    ASSERT_EQ(samples.nodes[s], ref.nodes[0]) << "sample " << s;
    for (int j = 0; j < w.N_max; ++j) {
      ASSERT_EQ(samples.x[s * 10 + static_cast<std::size_t>(j)], ref.x(j, 0));
      ASSERT_EQ(samples.t[s * 10 + static_cast<std::size_t>(j)], ref.t(j, 0));
      if (j < samples.nodes[s]) {
        ASSERT_EQ(samples.p[s * 10 + static_cast<std::size_t>(j)], ref.p(j, 0)) << "sample " << s << " node " << j;
      }
    }
    EXPECT_EQ(samples.p[s * 10], stream.events[i].p);  // node 0 is the event itself
    if (samples.split[s] == 0) ++(samples.label[s] == kReal ? train_real : train_noise);
  }
  EXPECT_EQ(train_real, 160u);
  EXPECT_EQ(train_noise, 160u);
  write_graph_samples(dir.file("d.h5"), samples);
  const GraphSamples back = read_graph_samples(dir.file("d.h5"));
  EXPECT_EQ(back.x, samples.x);
  EXPECT_EQ(back.t, samples.t);
  EXPECT_EQ(back.p, samples.p);
  EXPECT_EQ(back.nodes, samples.nodes);
  EXPECT_EQ(back.split, samples.split);
  EXPECT_EQ(back.event_index, samples.event_index);
  EXPECT_EQ(back.noise_rate, samples.noise_rate);
  EXPECT_EQ(back.noise_support_us, NoiseRateParams{}.support_us);
  EXPECT_EQ(back.noise_window_us, NoiseRateParams{}.window_us);
  // Each sample's noise rate is the estimate over the whole stream at its event.
  std::vector<float> rates(stream.size());
  NoiseRateEstimator(g, NoiseRateParams{}).estimate(stream.events, rates);
  for (std::size_t s = 0; s < samples.size(); ++s) ASSERT_EQ(samples.noise_rate[s], rates[samples.event_index[s]]) << "sample " << s;
  // Its event rate and pixel activity likewise, and both round trip.
  std::vector<float> noise(stream.size()), all(stream.size()), own(stream.size()), around(stream.size());
  NoiseRateEstimator(g, NoiseRateParams{}).estimate(stream.events, noise, all);
  PixelActivity(g).measure(stream.events, own, around);
  ASSERT_EQ(samples.activity.size(), 2 * samples.size());
  for (std::size_t s = 0; s < samples.size(); ++s) {
    ASSERT_EQ(samples.event_rate[s], all[samples.event_index[s]]) << "sample " << s;
    ASSERT_EQ(samples.activity[2 * s], own[samples.event_index[s]]) << "sample " << s;
    ASSERT_EQ(samples.activity[2 * s + 1], around[samples.event_index[s]]) << "sample " << s;
  }
  EXPECT_EQ(back.event_rate, samples.event_rate);
  EXPECT_EQ(back.activity, samples.activity);
  EXPECT_EQ(back.activity_bin_us, PixelActivity::kDefaultBinUs);
  // And its support counts, those over the whole stream at its event.
  EXPECT_EQ(back.support_counts, samples.support_counts);
  EXPECT_EQ(back.support_windows_us, support.windows_us);
  EXPECT_EQ(back.support_radius, support.radius);
  std::vector<std::uint8_t> counts(stream.size() * 2);
  SupportCounter(g, support).count(stream.events, counts);
  for (std::size_t s = 0; s < samples.size(); ++s)
    for (std::size_t d = 0; d < 2; ++d) ASSERT_EQ(samples.support_counts[s * 2 + d], counts[samples.event_index[s] * 2 + d]) << "sample " << s;
  GraphSamples more = samples;
  auto again = open_reader(dir.file("s.h5"));
  EXPECT_THROW(append_graph_samples(*again, chosen, w, 1, 0.8, 9, more, NoiseRateParams{}, SupportCountParams{2, {300, 3000}}), std::invalid_argument);
  auto raw_again = open_reader(dir.file("s.h5"));
  EXPECT_THROW(append_graph_samples(*raw_again, chosen, w, 1, 0.8, 9, more, NoiseRateParams{}, support, PixelActivity::kDefaultBinUs, 4096),
               std::invalid_argument);  // scaled activity beside raw
  // Scaled pixel activity: the values of a scaled meter, and the file keeps how they were taken.
  GraphSamples scaled;
  scaled.L = w.L;
  scaled.T_us = w.T_us;
  scaled.N_max = w.N_max;
  auto scaled_reader = open_reader(dir.file("s.h5"));
  append_graph_samples(*scaled_reader, chosen, w, 0, 0.8, 9, scaled, NoiseRateParams{}, support, PixelActivity::kDefaultBinUs, 4096);
  PixelActivity(g, PixelActivity::kDefaultBinUs, 4096).measure(stream.events, own, around);
  for (std::size_t s = 0; s < scaled.size(); ++s) ASSERT_EQ(scaled.activity[2 * s], own[scaled.event_index[s]]) << "sample " << s;
  EXPECT_NE(scaled.activity, samples.activity);
  scaled.scenes.push_back({dir.file("s.h5"), "test"});
  write_graph_samples(dir.file("scaled.h5"), scaled);
  EXPECT_EQ(read_graph_samples(dir.file("scaled.h5")).activity_floor_us, 4096);
  EXPECT_EQ(back.activity_floor_us, 0);
  ASSERT_EQ(back.scenes.size(), 1u);
  EXPECT_EQ(back.scenes[0].tag, "test");
  EXPECT_EQ(back.T_us, 3000);
  try {
    read_graph_samples(dir.file("s.h5"));  // an event file, not a graph-sample file
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("s.h5"), std::string::npos);
  }
}

TEST(GraphSampling, TagWeightsBalanceTagsAndScaleAnEmphasisedOne) {
  const GraphSamples s = test::two_tag_samples();
  EXPECT_EQ(tag_balanced_weights(s, 0), (std::vector<double>{2. / 3, 2. / 3, 2, 2. / 3}));
  EXPECT_EQ(tag_balanced_weights(s, 1), (std::vector<double>{1, 1}));
  // shot10hz at three times 5lux's total: totals 1 and 3 of a sum of 4 (the mean stays 1)
  const std::vector<double> w = tag_balanced_weights(s, 0, {{"shot10hz", 3}});
  ASSERT_EQ(w.size(), 4u);
  EXPECT_DOUBLE_EQ(w[0] + w[1] + w[3], 1);
  EXPECT_DOUBLE_EQ(w[2], 3);
  EXPECT_DOUBLE_EQ(w[0], w[1]);
  EXPECT_EQ(tag_balanced_weights(s, 0, {{"shot10hz", 1}}), tag_balanced_weights(s, 0));
  try {
    tag_balanced_weights(s, 0, {{"1lux", 2}});
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'1lux'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("5lux, shot10hz"), std::string::npos) << e.what();
  }
  for (const double bad : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()})
    EXPECT_THROW(tag_balanced_weights(s, 0, {{"5lux", bad}}), std::invalid_argument) << bad;
}

}  // namespace
}  // namespace evd
