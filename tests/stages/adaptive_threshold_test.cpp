// The adaptive operating point (stages/adaptive_threshold.hpp): the cut it settles on is where the
// balanced accuracy is best, whatever the share of signal; the model's own threshold until enough
// probes came; probes placed by stream position alone; the model file's settings round trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "model/gnn_transformer.hpp"
#include "stages/adaptive_threshold.hpp"

namespace evd {
namespace {

// Noise logits N(-2, 1), signal N(+2, 1), a probe of noise every 4 events, the model's threshold at
// 3: where the cut is after 200,000 events at the given share of signal. The best cut for balanced
// accuracy is 0 (the densities cross there), for any share of signal.
float settled_cut(OperatingPointParams params, double signal_share) {
  params.probe_every = 4;
  params.min_probes = 100;
  AdaptiveThreshold threshold(params, 3.f);
  std::mt19937_64 rng(7);
  std::normal_distribution<float> noise(-2.f, 1.f), signal(2.f, 1.f);
  std::bernoulli_distribution is_signal(signal_share);
  std::int64_t t = 0;
  EXPECT_EQ(threshold.cut(), 3.f);
  for (int i = 0; i < 200'000; ++i) {
    t += 5;
    if (i % 4 == 0) threshold.probe(noise(rng), 20.0);
    threshold.decide(is_signal(rng) ? signal(rng) : noise(rng), t);
  }
  return threshold.cut();
}

TEST(AdaptiveThreshold, SettlesWhereNoiseAndSignalDensitiesCrossWhateverTheSignalShare) {
  for (const double signal_share : {0.05, 0.3, 0.9}) EXPECT_NEAR(settled_cut({}, signal_share), 0.f, 0.5f) << "signal share " << signal_share;
}

// At a signal share of 30 %: the gain, 0.3 x (F_n - F_s), peaks at the crossing (0) at 0.29 and is
// 0.05 at the model's threshold 3. At 0.01 per logit the move pays for itself; at 0.2 no move does
// (the gain never grows faster than 0.3 x 0.4 per logit); a bound stops the cut short.
TEST(AdaptiveThreshold, AShiftCostAndABoundKeepTheCutNearTheModelsThreshold) {
  const auto settle = [](double shift_cost, float max_shift) {
    OperatingPointParams params;
    params.shift_cost = shift_cost;
    params.max_shift = max_shift;
    return settled_cut(params, 0.3);
  };
  EXPECT_NEAR(settle(0.0, OperatingPointParams::kNoShiftLimit), 0.f, 0.5f);
  EXPECT_NEAR(settle(0.01, OperatingPointParams::kNoShiftLimit), 0.f, 0.5f);
  EXPECT_EQ(settle(0.2, OperatingPointParams::kNoShiftLimit), 3.f);
  EXPECT_EQ(settle(0.0, 1.f), 2.f);  // as far as the bound
  EXPECT_EQ(settle(0.0, 0.f), 3.f);  // no edge within the bound: the model's threshold
  EXPECT_THROW(AdaptiveThreshold(OperatingPointParams{4, 1, 1, 1, -1.0}, 0.f), std::invalid_argument);
}

// At 90 % and at 2 % signal, at a cost of 0.3 per logit. Where most events are signal the gain is
// steep: scaled by the share of noise (about 0.1) the cost lets the cut go to the crossing, while
// the full cost stops it more than a logit short of it. On a stream of noise the scaled cost is the
// full one, and holds the cut where the full one does.
TEST(AdaptiveThreshold, AShiftCostByTheShareOfNoiseLetsTheCutMoveWhereMostEventsAreSignal) {
  const auto settle = [](double signal_share, bool by_noise) {
    OperatingPointParams params;
    params.shift_cost = 0.3;
    params.shift_cost_by_noise = by_noise;
    return settled_cut(params, signal_share);
  };
  EXPECT_GT(settle(0.9, false), 1.f);
  EXPECT_NEAR(settle(0.9, true), 0.f, 0.5f);
  EXPECT_EQ(settle(0.02, false), 3.f);
  EXPECT_EQ(settle(0.02, true), 3.f);
}

// The share raised to a power: at half signal the share-scaled cost still holds the cut more than
// a logit short of the crossing; raised to the 8th power it lets the cut reach it, while on a
// stream of noise (2 % signal) it is still nearly the full cost and holds the cut where that does.
TEST(AdaptiveThreshold, AShareRaisedToAPowerFreesStreamsWithSignalAndStillHoldsNoise) {
  const auto settle = [](double signal_share, double power) {
    OperatingPointParams params;
    params.shift_cost = 0.3;
    params.shift_cost_by_noise = true;
    params.noise_power = power;
    return settled_cut(params, signal_share);
  };
  EXPECT_GT(settle(0.5, 1.0), 1.f);
  EXPECT_NEAR(settle(0.5, 8.0), 0.f, 0.5f);
  EXPECT_EQ(settle(0.02, 8.0), 3.f);
}

TEST(AdaptiveThreshold, KeepsTheModelsThresholdUntilEnoughProbesCame) {
  OperatingPointParams params;
  params.min_probes = 1000;
  params.update_every = 10;
  AdaptiveThreshold threshold(params, 0.7f);
  for (int i = 0; i < 500; ++i) {
    threshold.probe(-5.f, 1.0);
    EXPECT_EQ(threshold.decide(0.69f, i), false);
    EXPECT_EQ(threshold.decide(0.71f, i), true);
  }
  EXPECT_EQ(threshold.cut(), 0.7f);
  EXPECT_THROW(AdaptiveThreshold(OperatingPointParams{0, 1, 1, 1}, 0.f), std::invalid_argument);
}

// Probes weigh the time they stand for: a burst of probes crowded into a short time counts as
// little as that time, so noise that is uniform in time is what the probes describe.
TEST(AdaptiveThreshold, ProbesWeighTheStreamTimeTheyStandFor) {
  OperatingPointParams params;
  params.min_probes = 10;
  params.update_every = 100;
  params.horizon_us = 1'000'000'000;
  AdaptiveThreshold threshold(params, 0.f);
  // Noise at -3 for most of the time, a burst of many probes at +1 in a short time: the probes'
  // mixture is mostly -3, so events at +1 are signal-like and events at -3 noise-like.
  for (int i = 0; i < 100; ++i) threshold.probe(-3.f, 1000.0);
  for (int i = 0; i < 1000; ++i) threshold.probe(1.f, 0.1);
  for (int i = 0; i < 1000; ++i) threshold.decide(i % 2 ? 1.f : -3.f, i);
  EXPECT_GT(threshold.cut(), -3.f);
  EXPECT_LE(threshold.cut(), 1.f);
}

// The pipeline's deliver node reads an event's time (memory another thread wrote) only when the cut
// is recomputed; both forms of decide() give the same decisions.
TEST(AdaptiveThreshold, AsksForTheTimeOnlyWhenTheCutIsRecomputed) {
  OperatingPointParams params;
  params.min_probes = 10;
  params.update_every = 256;
  AdaptiveThreshold lazy(params, 0.f), eager(params, 0.f);
  std::mt19937_64 rng(3);
  std::normal_distribution<float> logit(0.f, 3.f);
  int asked = 0;
  for (int i = 0; i < 1000; ++i) {
    if (i % 8 == 0) {
      const float z = logit(rng) - 2.f;
      lazy.probe(z, 40.0);
      eager.probe(z, 40.0);
    }
    const float z = logit(rng);
    const std::int64_t t = 5 * i;
    ASSERT_EQ(lazy.decide(z, [&] { ++asked; return t; }), eager.decide(z, t)) << "event " << i;
    ASSERT_EQ(lazy.cut(), eager.cut());
  }
  EXPECT_EQ(asked, 1 + 1000 / 256);  // the first event, then every 256th
  EXPECT_NE(lazy.cut(), 0.f);
}

// The cut is recomputed in vectors as wide as the CPU has; at every recomputation it is the edge
// the plain definition gives (histograms that decay, the first edge of the greatest gain less its
// shift cost, the cost scaled by the noise share or not, that share at a power),
// computed here in scalar double arithmetic in the same order.
TEST(AdaptiveThreshold, TheCutIsThePlainDefinitionsAtEveryRecomputation) {
  struct Variant {
    bool by_noise;
    double power;
  };
  for (const auto [by_noise, power] : {Variant{false, 1}, Variant{true, 1}, Variant{true, 2}}) {
    OperatingPointParams params;
    params.noise_power = power;
    params.min_probes = 16;
    params.update_every = 64;
    params.horizon_us = 20'000;
    params.shift_cost = 0.05;
    params.max_shift = 6.f;
    params.shift_cost_by_noise = by_noise;
    const float fixed = 0.5f;
    AdaptiveThreshold threshold(params, fixed);
    constexpr int kBins = AdaptiveThreshold::kBins;
    const auto bin_of = [](float z) {
      const float x = (std::clamp(z, -16.f, 16.f) + 16.f) * (kBins / 32.f);
      return std::min(kBins - 1, static_cast<int>(x));
    };
    const auto edge = [](int b) { return -16.f + static_cast<float>(b) * (32.f / kBins); };
    std::vector<double> events(kBins), probes(kBins);
    std::uint64_t probes_seen = 0;
    std::int64_t last_t = 0;
    float cut = fixed;
    std::mt19937_64 rng(11);
    std::normal_distribution<float> noise(-3.f, 1.5f), signal(2.f, 2.f);
    std::uniform_real_distribution<float> share(0.f, 1.f);
    int moved = 0;
    for (int i = 0; i < 20'000; ++i) {
      const std::int64_t t = 7 * i;
      if (i % 5 == 0) {
        const float z = noise(rng);
        threshold.probe(z, 35.0);
        probes[static_cast<std::size_t>(bin_of(z))] += 35.0;
        ++probes_seen;
      }
      const float z = share(rng) < 0.4f ? signal(rng) : noise(rng);
      ASSERT_EQ(threshold.decide(z, t), z >= cut) << "event " << i;
      events[static_cast<std::size_t>(bin_of(z))] += 1.0;
      if ((i + 1) % 64 != 0) continue;
      const double decay = std::exp(-static_cast<double>(t - last_t) / 20'000.0);
      last_t = t;
      std::vector<double> below_e(kBins + 1, 0.0), below_p(kBins + 1, 0.0);
      for (std::size_t b = 0; b < kBins; ++b) {
        events[b] *= decay;
        probes[b] *= decay;
        below_e[b + 1] = below_e[b] + events[b];
        below_p[b + 1] = below_p[b] + probes[b];
      }
      if (probes_seen >= params.min_probes) {
        // With the cost by noise: the events' share below the probes' median over the probes' share
        // there, raised to the power.
        double noise_share = 1;
        if (by_noise) {
          std::size_t at = 0;
          while (at < kBins && below_p[at] < 0.5 * below_p[kBins]) ++at;
          const double probes_below = below_p[at] / below_p[kBins];
          if (probes_below > 0) noise_share = std::min(1.0, below_e[at] / below_e[kBins] / probes_below);
          noise_share = std::pow(noise_share, power);
        }
        int best_bin = -1;
        double best = -std::numeric_limits<double>::infinity();
        for (int b = 0; b <= kBins; ++b) {
          const float shift = std::abs(edge(b) - fixed);
          if (shift > params.max_shift) continue;
          const auto k = static_cast<std::size_t>(b);
          const double gain = below_p[k] / below_p[kBins] - below_e[k] / below_e[kBins] - (by_noise ? params.shift_cost * shift * noise_share : params.shift_cost * shift);
          if (gain > best) best = gain, best_bin = b;
        }
        cut = best_bin < 0 ? fixed : edge(best_bin);
      }
      ASSERT_EQ(threshold.cut(), cut) << "after event " << i << (by_noise ? ", cost by noise" : "") << ", power " << power;
      moved += cut != fixed;
    }
    EXPECT_GT(moved, 100) << by_noise;  // the cut did move, so the comparison was not of the fixed threshold alone
  }
}

TEST(AdaptiveThreshold, ProbesArePlacedByPositionAloneAndCoverTheSensor) {
  const Geometry g{40, 30};
  std::set<int> pixels;
  int on = 0;
  for (std::uint64_t k = 0; k < 20'000; ++k) {
    const Event a = probe_at(k, 123, g), b = probe_at(k, 123, g);
    ASSERT_EQ(a, b);
    ASSERT_TRUE(g.contains(a.x, a.y));
    EXPECT_EQ(a.t, 123);
    pixels.insert(a.y * g.width + a.x);
    on += a.p;
  }
  EXPECT_EQ(pixels.size(), 1200u);  // 20,000 draws over 1,200 pixels miss none
  EXPECT_NEAR(on, 10'000, 500);
  EXPECT_NE(probe_at(1, 0, g), probe_at(2, 0, g));
}

TEST(AdaptiveThreshold, ModelFilesCarryTheOperatingPoint) {
  ModelSpec spec;
  OperatingPointParams params{8, 250'000, 64, 128, 0.004, 1.5f};
  spec.operating_point = params;
  const GnnTransformer model = GnnTransformer::random(spec, 3);
  ASSERT_TRUE(model.spec().operating_point);
  EXPECT_EQ(*model.spec().operating_point, params);
  EXPECT_NE(model.spec().name().find("adaptive operating point"), std::string::npos);
  EXPECT_FALSE(model.with_operating_point(std::nullopt).spec().operating_point);
  EXPECT_EQ(model.with_operating_point(std::nullopt).with_operating_point(params).spec().operating_point, params);
  auto meta = model.tensors().metadata;
  EXPECT_EQ(meta.at("operating_point"), "adaptive");
  for (const auto& [key, bad] : std::vector<std::pair<std::string, std::string>>{{"operating_point", "sometimes"}, {"probe_every", "0"}, {"probe_horizon_us", "x"},
                                                                                           {"probe_shift_cost", "-1"}, {"probe_max_shift", "cheap"},
                                                                                           {"probe_shift_cost_by_noise", "0.5"},
                                                                                           {"probe_shift_cost_noise_power", "-1"}}) {
    auto broken = meta;
    broken[key] = bad;
    EXPECT_THROW(OperatingPointParams::from_metadata(broken), std::invalid_argument) << key << " = " << bad;
  }
  auto without_shift = meta;  // files written before the shift settings decide as they did
  without_shift.erase("probe_shift_cost");
  without_shift.erase("probe_max_shift");
  EXPECT_EQ(OperatingPointParams::from_metadata(without_shift)->shift_cost, 0.0);
  EXPECT_EQ(OperatingPointParams::from_metadata(without_shift)->max_shift, OperatingPointParams::kNoShiftLimit);
  EXPECT_FALSE(OperatingPointParams::from_metadata(meta)->shift_cost_by_noise);
  OperatingPointParams by_noise = params;
  by_noise.shift_cost_by_noise = true;
  EXPECT_EQ(model.with_operating_point(by_noise).spec().operating_point, by_noise);
  EXPECT_EQ(model.with_operating_point(by_noise).tensors().metadata.at("probe_shift_cost_by_noise"), "1");
  EXPECT_FALSE(model.with_operating_point(by_noise).tensors().metadata.count("probe_shift_cost_noise_power"));  // 1: as before
  OperatingPointParams by_power = by_noise;
  by_power.noise_power = 4;
  EXPECT_EQ(model.with_operating_point(by_power).spec().operating_point, by_power);
  EXPECT_EQ(OperatingPointParams::from_metadata(model.with_operating_point(by_power).tensors().metadata)->noise_power, 4.0);
  meta.erase("probe_min");
  EXPECT_THROW(OperatingPointParams::from_metadata(meta), std::invalid_argument);
  EXPECT_FALSE(OperatingPointParams::from_metadata({{"operating_point", "fixed"}}));
}

}  // namespace
}  // namespace evd
