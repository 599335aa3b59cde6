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
#include <limits>
#include <vector>

#include <evdenoise/event.hpp>
#include "model/operating_point.hpp"

namespace evd {

class HotPixelMemory {
 public:
  // Throws std::invalid_argument for an unknown geometry or parameters that are off or invalid.
  HotPixelMemory(const Geometry& geometry, const HotPixelMemoryParams& params);

  // The decision for the stream's next event `e`, given the model's: false when the model removed
  // it or its pixel is held to be hot. Inline and with no branch on the cell, so that a loop over a
  // chunk's events has many cells' loads under way at once.
  bool decide(const Event& e, bool model_keep) {
    if (!geometry_.contains(e.x, e.y)) return model_keep;
    if (e.t >= bin_end_) [[unlikely]] enter_bin(e.t);
    const auto row = static_cast<std::size_t>(e.y);
    if (row_bin_[row] != bin_) [[unlikely]] turn_over(row);
    Cell& c = cells_[row * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(e.x)];
    const double removed = static_cast<double>(c.removed_current) + c.removed_previous, all = static_cast<double>(c.all_current) + c.all_previous;
    c.all_current = static_cast<std::uint16_t>(c.all_current + (c.all_current < kMost));
    c.removed_current = static_cast<std::uint16_t>(c.removed_current + (!model_keep & (c.removed_current < kMost)));
    return model_keep & !(removed >= params_.min_removed && removed >= params_.min_share * all);
  }

 private:
  // 8 bytes a pixel, read and written once per event in the pipeline's serial sink. The bins turn
  // over a row at a time, when an event first comes to the row in a new bin (2.8 KB for a row of
  // a DAVIS346), so that a cell needs no bin of its own, a decision no branch on its contents, and
  // no event waits for a pass over the whole sensor. Counts saturate at 65535.
  struct Cell {
    std::uint16_t removed_current = 0, removed_previous = 0, all_current = 0, all_previous = 0;
    Cell aged() const { return {0, removed_current, 0, all_current}; }
  };
  static constexpr std::uint16_t kMost = std::numeric_limits<std::uint16_t>::max();
  void enter_bin(std::int64_t t);  // the bin of t, past the last event's or the first event's
  void turn_over(std::size_t row);  // the row's counts brought to the current bin

  Geometry geometry_;
  HotPixelMemoryParams params_;
  bool started_ = false;
  std::int64_t first_t_ = 0;
  // Where the last event's bin ends: until then, no division (before the first event: at once).
  std::int64_t bin_end_ = std::numeric_limits<std::int64_t>::min();
  std::int64_t bin_ = 0;      // the last event's bin, counted from the first event's
  std::vector<Cell> cells_;
  std::vector<std::int64_t> row_bin_;  // per row, the bin its `current` counts are of
};

}  // namespace evd
