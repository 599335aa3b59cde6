// Noise of known rate merged into a recording, labelled (baselines.md, DND21-style injection):
// shot noise (Poisson per pixel, ON and OFF alike likely, per-pixel rates spread log-normally),
// leak noise (one ON event per pixel per period, random phase, jittered period) and hot pixels
// (a few pixels firing Poisson at a high rate).
//
// Promises: the output is the input with noise events merged in time order (a noise event at
// the same microsecond as a recorded one comes after it); every recorded event is kept, with its
// own label if the input has labels and kReal otherwise; injected events are kNoise. Noise
// covers the recording's span, from its first event to its last. The output depends only on
// the seed and the input events, not on how the input is cut into chunks. Streaming: memory
// does not grow with the recording.
#pragma once

#include <cstdint>
#include <queue>
#include <random>
#include <vector>

#include "io/event.hpp"

namespace evd {

struct NoiseSpec {
  double shot_rate_hz = 5.0;         // per pixel, averaged over the sensor
  double rate_spread_decades = 0.5;  // standard deviation of log10 of a pixel's shot rate (jAER: 0.5)
  double leak_rate_hz = 0.0;         // per pixel
  double leak_jitter = 0.2;          // standard deviation of a leak period, as a fraction of it
  int hot_pixels = 0;
  double hot_rate_hz = 300.0;        // each hot pixel
  std::uint64_t seed = 1;
};

struct NoiseCounts {
  std::uint64_t recorded = 0, shot_on = 0, shot_off = 0, leak = 0, hot = 0;
  std::uint64_t injected() const { return shot_on + shot_off + leak + hot; }
};

class NoiseInjector {
 public:
  // Throws std::invalid_argument for a negative or non-finite rate, spread or jitter, or more
  // hot pixels than the sensor has.
  NoiseInjector(const Geometry& geometry, const NoiseSpec& spec);

  // Replaces `out` with the events of `in` and the noise up to its last event.
  void inject(const EventChunk& in, EventChunk& out);

  const NoiseCounts& counts() const { return counts_; }
  const std::vector<std::uint32_t>& hot_pixels() const { return hot_; }  // y * width + x
  double shot_rate_hz(std::uint32_t pixel) const { return shot_rate_[pixel]; }

 private:
  enum class Source : std::uint8_t { shot, hot, leak };
  struct Pending {  // one leak pixel's next event, in the queue
    double t_us;
    std::uint32_t pixel;
    friend bool operator>(const Pending& a, const Pending& b) { return a.t_us != b.t_us ? a.t_us > b.t_us : a.pixel > b.pixel; }
  };
  void start(std::int64_t t0);
  double next_gap_us(double rate_hz) { return std::exponential_distribution<double>(rate_hz)(rng_) * 1e6; }
  double next_leak_period_us();
  // The next noise event strictly before `until` (microseconds), if any.
  bool next_before(double until, Event& e);

  Geometry geometry_;
  NoiseSpec spec_;
  std::mt19937_64 rng_;
  std::vector<double> shot_rate_;
  std::discrete_distribution<std::uint32_t> shot_pixel_;  // a shot event's pixel, by its rate
  double shot_total_hz_ = 0;
  std::vector<std::uint32_t> hot_;
  bool started_ = false;
  double next_shot_ = 0, next_hot_ = 0;  // continuous times, microseconds
  std::priority_queue<Pending, std::vector<Pending>, std::greater<>> leaks_;
  NoiseCounts counts_;
};

}  // namespace evd
