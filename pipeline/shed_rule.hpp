// When a live source's backlog is shed (Overload::shed and drop): the age of the oldest chunk the
// model has not decided, against the latency budget, with hysteresis. A backlog is shed once that
// chunk has waited three quarters of the budget; while shedding has gone on within the last five
// budgets, already at half of it.
//
// Why two levels. A shed chunk still waits in the output sequencer for the model's chunks before
// it, so under a sustained overload the level sets the tail: half the budget keeps the p99.9
// latency near the budget at 200 % load, three quarters lets it reach 1.2-1.3 times it
// (docs/speed.md). At half the load a backlog only grows while the machine pauses the workers for
// a few milliseconds, and two workers then drain it at twice the pace it came: half the budget
// shed such backlogs that the model would have decided in time, three quarters leaves them be.
// The overload is told from the pause by what happened last: whether anything was shed lately.
//
// Promises: pure bookkeeping on the times it is given (nanoseconds on one clock, in order); no
// clock, no thread safety (the producer's, under its lock).
#pragma once

#include <cstdint>
#include <limits>

namespace evd {

class ShedRule {
 public:
  explicit ShedRule(std::int64_t budget_ns) : budget_ns_(budget_ns) {}

  // Whether a backlog whose oldest undecided chunk has waited `age_ns` is shed at `now_ns`.
  bool sheds(std::int64_t age_ns, std::int64_t now_ns) const {
    const bool shedding_lately = last_shed_ns_ != kNever && now_ns - last_shed_ns_ <= kMemoryInBudgets * budget_ns_;
    return age_ns > (shedding_lately ? budget_ns_ / 2 : budget_ns_ / 4 * 3);
  }
  // Something was shed at `now_ns` (by this rule or for any other reason, such as a full graph).
  void shed_at(std::int64_t now_ns) { last_shed_ns_ = now_ns; }

  static constexpr std::int64_t kMemoryInBudgets = 5;

 private:
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::min();
  std::int64_t budget_ns_;
  std::int64_t last_shed_ns_ = kNever;
};

}  // namespace evd
