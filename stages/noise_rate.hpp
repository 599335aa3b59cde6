// A causal estimate of a stream's background-activity rate, the input of a noise-calibrated
// model (model/noise_calibration.hpp): events per second per pixel that none of their 8
// neighbours supported within `support_us` (BAF's test), counted over the trailing `window_us`
// (over the time seen so far while the stream is younger than that, and at least 1 ms); and,
// when asked, the rate of all events over the same window (the stream's density).
//
// Promises: an event's rate counts the events up to and including it, in stream order, and
// nothing after it: a stream cut anywhere gives the same rates before the cut. Events outside the
// geometry are not counted and get the rate of the event before them.
#pragma once

#include <span>
#include <vector>

#include "model/noise_calibration.hpp"
#include "stages/filters/neighbour_support.hpp"

namespace evd {

class NoiseRateEstimator {
 public:
  NoiseRateEstimator(const Geometry& geometry, const NoiseRateParams& params);
  // The rate after each event of `events` (the stream's next events, in time order), Hz/pixel;
  // with `event_rate_hz`, also the stream's rate of all (valid) events over the same window.
  void estimate(std::span<const Event> events, std::span<float> rate_hz, std::span<float> event_rate_hz = {});

 private:
  NoiseRateParams params_;
  double pixels_;
  NeighbourSupportFilter support_;
  std::vector<Decision> supported_;
  // Times of the unsupported events in [head_, tail_), those within the window: a vector with a
  // moving head, compacted now and then, and appended to without a branch (every event's time is
  // written at tail_, which moves on when it is unsupported); a deque cost half the estimate.
  std::vector<std::int64_t> unsupported_;
  std::size_t head_ = 0, tail_ = 0;
  std::vector<std::int64_t> all_;  // likewise, every valid event's time (for the event rate)
  std::size_t all_head_ = 0;
  float last_all_ = 0.f;
  double steady_scale_;  // Hz/pixel per counted event once the stream is a window old
  std::int64_t first_t_ = 0;
  bool started_ = false;
  float last_ = 0.f;
};

}  // namespace evd
