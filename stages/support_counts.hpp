// The support an event has over a square around it, the other input of a noise-calibrated model
// (model/noise_calibration.hpp): for each of several windows, how many of the (2R+1)^2 - 1 pixels
// around the event last fired with the event's polarity within that window before it (STCF's
// count, at several timescales at once). Kept for the whole sensor and read in stream order,
// before the pipeline splits the sensor into shards.
//
// Promises: an event's counts depend on the events before it in stream order and on nothing after
// it. Events outside the geometry get counts of 0 and change nothing.
#pragma once

#include <array>
#include <span>
#include <vector>

#include <evdenoise/event.hpp>
#include "model/noise_calibration.hpp"
#include "stages/time_base.hpp"

namespace evd {

class SupportCounter {
 public:
  // Throws std::invalid_argument on params without windows or out of range.
  SupportCounter(const Geometry& geometry, const SupportCountParams& params);
  // The counts of each event of `events` (the stream's next events, in time order): those of
  // event i at counts[i * windows + d], window d as in the params.
  void count(std::span<const Event> events, std::span<std::uint8_t> counts);
  // The counts an event `e` would get now, without recording it (a probe; out: windows() values).
  void count_probe(const Event& e, std::span<std::uint8_t> out) const;
  // Asks the cache for the square that counting `e` reads (no effect on any count).
  void prefetch(const Event& e) const;
  std::size_t windows() const { return window_count_; }

 private:
  Geometry geometry_;
  int radius_;
  std::size_t window_count_;
  // One per window, the lanes of support_counts.cpp's vectors: at most TimeBase::kRange; unused ones 0.
  std::array<std::int32_t, SupportCountParams::kMaxWindows> windows_{};
  // Last time per pixel and polarity, on a grid padded by the radius with "never" so that the
  // square is read with no border branches.
  std::size_t stride_;
  std::vector<std::int32_t> last_[2];  // offsets from time_'s base
  TimeBase time_;
  bool started_ = false;
};

}  // namespace evd
