// How much of a stretch of time a thread spent inside one kind of call (the producer inside
// Denoiser::push()): the overload budget counts only that part of an event's wait, since
// lateness from before the events reached the call (a source that delivered late, a thread the
// machine did not run) is nothing that shedding can win back.
// Promises: inside(since, now) is never more than now - since; it counts every recorded call
// that overlaps [since, now] by its overlap. Before the first call the thread was outside; once
// calls have been forgotten (only the last `remembered_calls` are kept), time older than the
// oldest kept one counts as inside: no excuse for what it cannot see. Not thread-safe: one
// caller, under its lock.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>

namespace evd {

class TimeInside {
 public:
  explicit TimeInside(std::size_t remembered_calls = 4096) : capacity_(std::max<std::size_t>(1, remembered_calls)) {}

  // One call, from `entered` to `left` (nanoseconds on one clock, in order of time).
  void record(std::int64_t entered, std::int64_t left) {
    if (calls_.size() == capacity_) {
      calls_.pop_front();
      forgot_ = true;
    }
    const std::int64_t before = calls_.empty() ? 0 : calls_.back().total_before + (calls_.back().left - calls_.back().entered);
    calls_.push_back({entered, std::max(entered, left), before});
  }

  // Time inside recorded calls between `since` and `now` (now at or after the last call's end).
  std::int64_t inside(std::int64_t since, std::int64_t now) const {
    if (since >= now || calls_.empty()) return 0;
    const Call& first = calls_.front();
    if (forgot_ && since < first.entered) return now - since - outside_between(first.entered, now);
    return total_until(now) - total_until(since);
  }

 private:
  struct Call {
    std::int64_t entered, left;
    std::int64_t total_before;  // inside time of every call recorded before this one
  };

  // Inside time of all calls ever recorded, up to `t` (only differences of it are used).
  std::int64_t total_until(std::int64_t t) const {
    // The last call that began at or before t.
    auto it = std::upper_bound(calls_.begin(), calls_.end(), t, [](std::int64_t v, const Call& c) { return v < c.entered; });
    if (it == calls_.begin()) return 0;
    const Call& c = *std::prev(it);
    return c.total_before + (std::min(t, c.left) - c.entered);
  }
  std::int64_t outside_between(std::int64_t from, std::int64_t now) const {
    return (now - from) - (total_until(now) - total_until(from));
  }

  std::size_t capacity_;
  std::deque<Call> calls_;
  bool forgot_ = false;
};

}  // namespace evd
