// A labelled stream that needs no input: a bar sweeping across the sensor (real events at its
// leading ON and trailing OFF edges) under uniform shot noise. Events come out in time order,
// one millisecond per call, with label 1 for the bar's events and 0 for the noise; the same seed
// gives the same stream. It is a smoke-test source; the physically modelled simulator is
// separate.
#pragma once

#include <cstdint>
#include <random>

#include <evdenoise/event.hpp>

namespace evd {

struct SyntheticSceneConfig {
  Geometry geometry{346, 260};
  double duration_s = 1.0;
  double bar_speed_px_per_s = 400.0;
  int bar_width_px = 16;
  double shot_noise_hz_per_pixel = 2.0;
  std::int64_t start_us = 0;
  std::uint64_t seed = 1;
};

class SyntheticScene {
 public:
  explicit SyntheticScene(const SyntheticSceneConfig& config);
  // Replaces `out` with the next millisecond of events (possibly none); false once the duration
  // has been produced.
  bool next(EventChunk& out);

 private:
  void add_edge_crossings(std::int64_t from_us, std::int64_t to_us, EventChunk& out);
  void add_noise(std::int64_t from_us, std::int64_t to_us, EventChunk& out);

  SyntheticSceneConfig config_;
  std::mt19937_64 rng_;
  std::int64_t now_us_ = 0;
  std::int64_t end_us_ = 0;
};

}  // namespace evd
