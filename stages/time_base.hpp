// Event times as 32-bit offsets from a base that moves: the one time scheme of every per-pixel
// store of times in the pipeline (the support counts, the neighbour-support filters, the
// neighbourhood index). 32-bit offsets halve the memory of 64-bit times, and these stores are
// what the cache holds.
//
// Promises: offset_of(t) is in [0, kRange) (kRange = 2^30 us, about 18 minutes). "Never" is
// kNever = -2^30, which no window shorter than kRange reaches from an offset >= 0. When a time
// leaves the range the base moves to put it in the middle (t - 2^29), so that neither a long
// stream nor a step back moves it again soon, and each stored offset is shifted with shifted():
// clamped to [kNever, kRange), never staying never. Comparisons between stored offsets and the
// offsets of later times are the comparisons of the times themselves, except that a time more
// than 2^30 us older than the base reads as never.
#pragma once

#include <algorithm>
#include <cstdint>

#include <evdenoise/event_filter.hpp>  // kLongestFilterWindowUs

namespace evd {

class TimeBase {
 public:
  static constexpr std::int32_t kNever = -(std::int32_t{1} << 30);
  static constexpr std::int64_t kRange = std::int64_t{1} << 30;
  static_assert(kRange == kLongestFilterWindowUs, "a filter's window must fit in the offsets' range");

  // The offset of `t`. When `t` is outside the range the base moves first and `shift_stored(delta)`
  // is called, which must replace every stored offset v by shifted(v, delta).
  template <class ShiftStored>
  std::int32_t offset_of(std::int64_t t, ShiftStored&& shift_stored) {
    if (t - base_ < 0 || t - base_ >= kRange) [[unlikely]] {
      const std::int64_t new_base = t - kRange / 2;
      shift_stored(base_ - new_base);
      base_ = new_base;
    }
    return static_cast<std::int32_t>(t - base_);
  }
  // The offset `t` would have without moving the base (a probe), clamped to [0, kRange).
  std::int32_t peek(std::int64_t t) const { return static_cast<std::int32_t>(std::clamp<std::int64_t>(t - base_, 0, kRange - 1)); }
  // A stored offset after the base moved by -delta.
  static std::int32_t shifted(std::int32_t stored, std::int64_t delta) {
    return stored == kNever ? kNever : static_cast<std::int32_t>(std::clamp<std::int64_t>(stored + delta, kNever, kRange - 1));
  }
  std::int64_t base() const { return base_; }

 private:
  std::int64_t base_ = 0;
};

}  // namespace evd
