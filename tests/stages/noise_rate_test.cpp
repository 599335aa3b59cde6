// The stream noise-rate estimate (stages/noise_rate.hpp): exact on a hand-made stream, close to
// the closed form on Poisson shot noise, the same however the stream is cut into calls, causal,
// and blind to events outside the geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "stages/noise_rate.hpp"

namespace evd {
namespace {

std::vector<float> rates_of(const Geometry& g, const NoiseRateParams& p, const std::vector<Event>& events, std::size_t call_size) {
  NoiseRateEstimator estimator(g, p);
  std::vector<float> out(events.size());
  for (std::size_t i = 0; i < events.size(); i += call_size) {
    const std::size_t n = std::min(call_size, events.size() - i);
    estimator.estimate(std::span<const Event>(events.data() + i, n), std::span<float>(out.data() + i, n));
  }
  return out;
}

// Shot noise: every pixel fires as a Poisson process of `hz`.
std::vector<Event> shot_noise(const Geometry& g, double hz, double seconds, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::exponential_distribution<double> gap(hz * g.width * g.height / 1e6);
  std::uniform_int_distribution<int> x(0, g.width - 1), y(0, g.height - 1);
  std::vector<Event> events;
  for (double t = gap(rng); t < seconds * 1e6; t += gap(rng))
    events.push_back(Event{static_cast<std::int64_t>(t), static_cast<std::int16_t>(x(rng)), static_cast<std::int16_t>(y(rng)), 1});
  return events;
}

TEST(NoiseRate, ExactOnAHandMadeStream) {
  const Geometry g{10, 10};
  const NoiseRateParams p{1000, 10'000};
  const std::vector<Event> events = {
      {0, 0, 0, 1},       // unsupported; the stream is 0 us old: counted over the 1 ms minimum
      {500, 1, 0, 1},     // supported by (0, 0), 500 us before
      {1500, 1, 1, 0},    // (1, 0) fired 1000 us before: not within (the test is strict), unsupported
      {20'000, 5, 5, 1},  // unsupported; the first two have left the 10 ms window
  };
  const auto r = rates_of(g, p, events, 100);
  EXPECT_FLOAT_EQ(r[0], 1e6f / (1000 * 100));  // 1 event in 1 ms over 100 pixels: 10 Hz
  EXPECT_FLOAT_EQ(r[1], 1e6f / (1000 * 100));
  EXPECT_FLOAT_EQ(r[2], 2e6f / (1500 * 100));  // 2 in the 1.5 ms seen so far
  EXPECT_FLOAT_EQ(r[3], 1e6f / (10'000 * 100));  // 1 in the whole 10 ms window: 1 Hz
  // The event rate counts every event over the same window, on the same scale.
  NoiseRateEstimator both(g, p);
  std::vector<float> noise(events.size()), all(events.size());
  both.estimate(events, noise, all);
  EXPECT_EQ(noise, r);
  EXPECT_FLOAT_EQ(all[0], 1e6f / (1000 * 100));
  EXPECT_FLOAT_EQ(all[1], 2e6f / (1000 * 100));
  EXPECT_FLOAT_EQ(all[2], 3e6f / (1500 * 100));
  EXPECT_FLOAT_EQ(all[3], 1e6f / (10'000 * 100));
}

TEST(NoiseRate, ShotNoiseGivesTheClosedForm) {
  // A noise event is unsupported when none of its 8 neighbours fired in the last support_us:
  // probability exp(-8 r dt); the estimate is that share of r.
  const Geometry g{64, 48};
  const NoiseRateParams p;
  for (const double hz : {2.0, 10.0, 40.0}) {
    const auto events = shot_noise(g, hz, 1.0, 7);
    const auto r = rates_of(g, p, events, 4096);
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < events.size(); ++i)
      if (events[i].t > 200'000) {
        sum += r[i];
        ++n;
      }
    const double expected = hz * std::exp(-8 * hz * static_cast<double>(p.support_us) * 1e-6);
    EXPECT_NEAR(sum / static_cast<double>(n), expected, 0.04 * expected) << hz << " Hz";
  }
}

TEST(NoiseRate, TheSameForAnyCutAndCausal) {
  const Geometry g{32, 24};
  const auto events = shot_noise(g, 30, 0.5, 3);
  const NoiseRateParams p{2000, 20'000};
  const auto whole = rates_of(g, p, events, events.size());
  EXPECT_EQ(rates_of(g, p, events, 1), whole);
  EXPECT_EQ(rates_of(g, p, events, 777), whole);
  const std::vector<Event> prefix(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(events.size() / 3));
  const auto head = rates_of(g, p, prefix, 100);
  EXPECT_TRUE(std::equal(head.begin(), head.end(), whole.begin())) << "a rate must not depend on later events";
}

TEST(NoiseRate, EventsOutsideTheGeometryAreNotCounted) {
  const Geometry g{32, 24};
  const auto events = shot_noise(g, 30, 0.2, 5);
  const NoiseRateParams p;
  std::vector<Event> with_invalid;
  std::vector<std::size_t> original;
  for (std::size_t i = 0; i < events.size(); ++i) {
    if (i % 50 == 10) with_invalid.push_back(Event{events[i].t, 40, 3, 1});  // x beyond the width
    original.push_back(with_invalid.size());
    with_invalid.push_back(events[i]);
  }
  const auto clean = rates_of(g, p, events, 512);
  const auto mixed = rates_of(g, p, with_invalid, 512);
  for (std::size_t i = 0; i < events.size(); ++i) ASSERT_EQ(mixed[original[i]], clean[i]) << "event " << i;
  for (std::size_t k = 1; k < with_invalid.size(); ++k) {
    if (with_invalid[k].x >= g.width) {
      ASSERT_EQ(mixed[k], mixed[k - 1]) << "an invalid event keeps the rate before it";
    }
  }
}

}  // namespace
}  // namespace evd
