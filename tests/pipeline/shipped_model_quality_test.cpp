// The shipped model's quality, held to floors below what it measured, so that a change to the
// features, the operating point or the hot-pixel memory that costs accuracy fails here rather
// than in the next evaluation run. Training data only: a training recording with this
// project's own injected noise (the mid mix of datasets/generalization.sh, a seed no script
// uses), against the STCF setting a user would tune on the training recordings; and another
// looped to 2 s, long enough for the hot-pixel memory to act.
#include <gtest/gtest.h>

#include <cstdio>
#include <memory>
#include <string>
#include <unordered_set>
#include <vector>

#include <evdenoise/denoiser.hpp>
#include <evdenoise/event_filter.hpp>
#include <evdenoise/reader.hpp>
#include "stages/metrics.hpp"
#include "stages/noise_injection.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

NoiseSpec mid_mix(int hot_pixels, std::uint64_t seed) {
  return {.shot_rate_hz = 2.0, .rate_spread_decades = 0.5, .leak_rate_hz = 0.2, .leak_jitter = 0.15, .hot_pixels = hot_pixels, .hot_rate_hz = 50,
          .hot_rate_max_hz = 1000, .hot_fixed_polarity = true, .ignore_input_labels = true, .seed = seed};
}

struct Scored {
  Confusion all;
  std::uint64_t hot = 0, hot_kept = 0;  // the hot pixels' noise events
  double balanced() const { return measures(all).balanced_accuracy.value_or(0); }
  double hot_removed() const { return hot ? 1.0 - static_cast<double>(hot_kept) / static_cast<double>(hot) : 1.0; }
};

Scored score(const EventChunk& stream, const std::vector<Decision>& decisions, const Geometry& g, const std::vector<std::uint32_t>& hot_pixels) {
  const std::unordered_set<std::uint32_t> hot(hot_pixels.begin(), hot_pixels.end());
  Scored s;
  for (std::size_t i = 0; i < stream.events.size(); ++i) {
    const Event& e = stream.events[i];
    const bool real = stream.labels[i] == kReal, kept = decisions[i].keep != 0;
    s.all.add(real, kept);
    if (!real && hot.count(static_cast<std::uint32_t>(e.y) * static_cast<std::uint32_t>(g.width) + static_cast<std::uint32_t>(e.x))) {
      ++s.hot;
      s.hot_kept += kept;
    }
  }
  return s;
}

std::vector<Decision> with_model(const EventChunk& stream, const Geometry& g, bool hot_pixel_memory) {
  DenoiserConfig config{.geometry = g, .batch_size = 256, .threads = 2};
  config.hot_pixel_memory = hot_pixel_memory;
  Denoiser d(load_model(EVD_SOURCE_DIR "/data/models/default.safetensors"), config);
  d.push(stream.events);
  d.flush();
  std::vector<Decision> out;
  d.pull(out);
  return out;
}

std::vector<Decision> with_filter(const EventChunk& stream, const Geometry& g, const std::string& spec) {
  std::vector<Decision> out(stream.events.size());
  make_filter(spec, g)->decide(stream.events, out);
  return out;
}

TEST(ShippedModel, OnATrainingRecordingWithInjectedNoiseItBeatsTheTunedStcf) {
  EVD_REQUIRE_SHARED(path, "aestream-davis346/davis.aedat4");
  const EventChunk recording = read_all(path);
  const Geometry g{346, 260};
  NoiseInjector injector(g, mid_mix(g.width * g.height / 5000, 4242));
  EventChunk stream;
  injector.inject(recording, stream);
  ASSERT_EQ(stream.events.size(), stream.labels.size());
  const Scored model = score(stream, with_model(stream, g, true), g, injector.hot_pixels());
  // The setting tuned on the training recordings for this mix (datasets/generalization.sh).
  const Scored stcf = score(stream, with_filter(stream, g, "stcf:k=3,radius=2,dt=12500"), g, injector.hot_pixels());
  std::printf("model: bal. acc. %.4f, hot %llu of %llu kept; STCF: %.4f\n", model.balanced(), static_cast<unsigned long long>(model.hot_kept),
              static_cast<unsigned long long>(model.hot), stcf.balanced());
  // Measured with the file shipped on 2026-12-24: 0.868 against 0.810.
  EXPECT_GT(model.balanced(), 0.85) << "model " << model.balanced() << ", STCF " << stcf.balanced();
  EXPECT_GT(model.balanced(), stcf.balanced() + 0.03) << "model " << model.balanced() << ", STCF " << stcf.balanced();
  EXPECT_GT(model.hot_removed(), 0.95) << model.hot << " hot-pixel events, " << model.hot_kept << " kept";
}

TEST(ShippedModel, OnALongStreamTheHotPixelMemoryRemovesWhatTheModelKeeps) {
  EVD_REQUIRE_SHARED(path, "emlb-demo-davis346/demo-01.aedat4");
  const EventChunk recording = read_all(path);
  const Geometry g{346, 260};
  // The recording looped to about 2 s, each copy after the one before: long enough for the
  // memory's window of one to two bins of 0.52 s to fill.
  EventChunk looped;
  const std::int64_t span = recording.events.back().t - recording.events.front().t + 1;
  for (int copy = 0; copy < 4; ++copy)
    for (Event e : recording.events) {
      e.t += copy * span;
      looped.events.push_back(e);
    }
  NoiseInjector injector(g, mid_mix(3 * g.width * g.height / 5000, 4343));
  EventChunk stream;
  injector.inject(looped, stream);
  const Scored with = score(stream, with_model(stream, g, true), g, injector.hot_pixels());
  const Scored without = score(stream, with_model(stream, g, false), g, injector.hot_pixels());
  // Measured with the file shipped on 2026-12-24: 54 of 26,801 hot-pixel events kept with the
  // memory, 124 without it; balanced accuracy 0.9411 and 0.9410.
  std::printf("with the memory: bal. acc. %.4f, hot %llu of %llu kept; without: %.4f, %llu kept\n", with.balanced(),
              static_cast<unsigned long long>(with.hot_kept), static_cast<unsigned long long>(with.hot), without.balanced(),
              static_cast<unsigned long long>(without.hot_kept));
  EXPECT_GT(with.hot_removed(), 0.99) << with.hot << " hot-pixel events, " << with.hot_kept << " kept";
  EXPECT_LT(with.hot_kept, without.hot_kept) << "the memory removed nothing the model kept";
  EXPECT_GT(with.balanced(), without.balanced() - 0.002) << "with " << with.balanced() << ", without " << without.balanced();
}

}  // namespace
}  // namespace evd
