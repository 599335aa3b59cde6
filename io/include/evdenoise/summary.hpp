// What a stream holds, gathered chunk by chunk: counts, ranges, rates, polarity and label
// balance. Used by `evdenoise info` and by the tests that check recordings against their
// PROVENANCE.md.
#pragma once

#include <cstdint>
#include <limits>

#include <evdenoise/event.hpp>

namespace evd {

struct StreamSummary {
  std::uint64_t events = 0;
  std::uint64_t on = 0;
  std::uint64_t labelled = 0;     // events that carried a label
  std::uint64_t label_real = 0;   // of those, label 1
  std::int64_t first_t = 0;
  std::int64_t last_t = 0;
  int min_x = std::numeric_limits<int>::max(), max_x = -1;
  int min_y = std::numeric_limits<int>::max(), max_y = -1;
  std::uint64_t non_monotonic = 0;  // steps back in time within the delivered stream
  std::int64_t peak_window_us = 1'000;
  std::uint64_t peak_window_events = 0;  // most events in one aligned window of peak_window_us

  void add(const EventChunk& chunk);
  std::uint64_t off() const { return events - on; }
  std::int64_t duration_us() const { return events ? last_t - first_t : 0; }
  double mean_rate_ev_per_s() const;
  double peak_rate_ev_per_s() const;

 private:
  std::int64_t window_ = std::numeric_limits<std::int64_t>::min();
  std::uint64_t window_events_ = 0;
};

}  // namespace evd
