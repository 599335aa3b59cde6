// Private: what every format reader shares: the checks an event passes on its way out
// (geometry, monotonic time) and counter unwrapping.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include <evdenoise/reader.hpp>

namespace evd::detail {

// Unwraps an N-bit timestamp counter: a drop of more than 2^(N-1) from the previous raw value is
// a wrap (adds 2^N); a smaller drop is left alone for the monotonic check to count.
class CounterUnwrapper {
 public:
  explicit CounterUnwrapper(int bits) : period_(std::int64_t{1} << bits), half_(period_ / 2) {}

  std::int64_t operator()(std::int64_t raw, std::uint64_t& wraps) {
    if (has_previous_ && previous_raw_ - raw > half_) {
      offset_ += period_;
      ++wraps;
    }
    has_previous_ = true;
    previous_raw_ = raw;
    return offset_ + raw;
  }

 private:
  std::int64_t period_;
  std::int64_t half_;
  std::int64_t offset_ = 0;
  std::int64_t previous_raw_ = 0;
  bool has_previous_ = false;
};

class ReaderBase : public EventReader {
 protected:
  using EventReader::EventReader;

  // Appends one decoded event to `out` unless it is outside the geometry or steps back in time
  // under BackwardsPolicy::drop; every refusal is counted.
  void admit(EventChunk& out, std::int64_t t, int x, int y, int p) {
    if (accept(t, x, y)) out.events.push_back(make_event(t, x, y, p));
  }
  void admit(EventChunk& out, std::int64_t t, int x, int y, int p, std::uint8_t label) {
    if (accept(t, x, y)) {
      out.events.push_back(make_event(t, x, y, p));
      out.labels.push_back(label);
    }
  }

  // Throws FormatError at `offset` of this reader's file.
  [[noreturn]] void fail(std::uint64_t offset, const std::string& problem) const {
    throw FormatError(path_, offset, problem);
  }
  // Requires a known geometry: from the file, else from the options.
  void settle_geometry(Geometry from_file, const std::string& where_looked);

 private:
  static Event make_event(std::int64_t t, int x, int y, int p) {
    Event e;
    e.t = t;
    e.x = static_cast<std::int16_t>(x);
    e.y = static_cast<std::int16_t>(y);
    e.p = static_cast<std::uint8_t>(p != 0);
    return e;
  }

  bool accept(std::int64_t& t, int x, int y) {
    if (!geometry_.contains(x, y)) {
      ++stats_.out_of_geometry;
      return false;
    }
    if (t < last_t_) [[unlikely]] {
      if (!handle_backwards(t)) return false;
    }
    last_t_ = t;
    ++stats_.events;
    return true;
  }
  bool handle_backwards(std::int64_t& t);

  std::int64_t last_t_ = std::numeric_limits<std::int64_t>::min();
};

}  // namespace evd::detail
