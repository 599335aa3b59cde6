// Beyond the paper: a pixel whose events the model keeps removing is treated as hot, and its
// other events are removed too.
//
// A hot pixel that fires at a few tens of Hz inside a busy part of the scene has, at each of its
// events, about the same neighbourhood as the scene's own events there: a decision on one event's
// past removes most of its events but not all of them. Over a second, though, what the model
// removed at that pixel stands out: tens of events, where a pixel of the scene loses a few (its
// share of the stream's noise, and the model's misses). HotPixelMemory counts, per pixel, the
// events the model removed and all its events over the current and the previous bin of `bin_us`
// (a window of one to two bins), and removes an event whose pixel has had at least `min_removed`
// events removed, and at least `min_share` of its events: a pixel that fires thousands of times
// a second and that the model mostly keeps (a flickering light, a sensor's own hot pixel that
// training data labelled real) is the model's call, not the memory's. The events the memory
// removes are not counted as removed, so that a pixel is released once the model stops removing
// its events.
//
// Promises: fed in stream order, the same events and decisions give the same results (an event
// earlier than the one before it counts in that one's bin); an event's result depends only on
// the events before it. Events outside the geometry pass unchanged.
#pragma once

#include <cstdint>
#include <vector>

#include <evdenoise/event.hpp>
#include "model/operating_point.hpp"

namespace evd {

class HotPixelMemory {
 public:
  // Throws std::invalid_argument for an unknown geometry or parameters that are off or invalid.
  HotPixelMemory(const Geometry& geometry, const HotPixelMemoryParams& params);

  // The decision for the stream's next event `e`, given the model's: false when the model removed
  // it or its pixel is held to be hot.
  bool decide(const Event& e, bool model_keep);

 private:
  struct Cell {
    std::uint32_t bin = 0;  // the bin the `current` counts are of, from 2 before the first event's: 0 is never
    std::uint16_t removed_current = 0, removed_previous = 0, all_current = 0, all_previous = 0;
  };
  std::uint32_t enter_bin(std::int64_t t);  // the bin of t, past the last event's or the first event's

  Geometry geometry_;
  HotPixelMemoryParams params_;
  bool started_ = false;
  std::int64_t first_t_ = 0;
  std::int64_t bin_end_ = 0;  // where the last event's bin ends: until then, no division
  std::uint32_t bin_ = 0;
  std::vector<Cell> cells_;
};

}  // namespace evd
