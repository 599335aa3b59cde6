// When a live source's backlog is shed (Overload::shed and drop): the age of the oldest chunk the
// model has not decided, against the latency budget, with hysteresis; and a pause of the machine,
// which in a calm is ridden out rather than shed.
//
// The levels. A backlog is shed once that chunk has waited three quarters of the budget; while
// shedding has gone on within the last five budgets, already at half of it; in a calm (below),
// once it has waited the whole budget. A shed chunk still waits in the output sequencer for the
// model's chunks before it, so under a sustained overload the level sets the tail: half the
// budget keeps the p99.9 latency near the budget at 200 % load, three quarters lets it reach
// 1.2-1.3 times it (docs/speed.md). At half the load a backlog that grew while the machine held
// the workers back for a few milliseconds is drained by two workers at twice the pace it came:
// three quarters leaves it to the model, and in a calm, where a backlog is more likely the machine
// slowing for a moment than an overload beginning, the whole budget does (the chunk would then
// miss it).
//
// A pause. Now and then the machine takes a CPU away for about 100 ms. The thread on it keeps what
// it holds: a worker its chunk and its shard's index, so that nothing behind the chunk can be
// decided until the CPU comes back; the source the events it has not pushed, which then come all
// at once. The events of the pause miss the budget whatever the policy, and shedding them only
// spares the events after them the drain, which at a light load is short (at half the load about
// as long as the pause). So a pause that comes in a calm (nothing shed for kCalmInBudgets budgets,
// and as long watched: no overload under way) is ridden out. Once something the stream passes
// through has been held up for a quarter of the budget (the output standing still with a backlog,
// the source inside push() or late to it; a chunk takes well under a millisecond), the backlog is
// left to the model until it is young again (a quarter of the budget, one budget on at least). The
// ride ends early when the oldest undecided chunk grows older than the longest hold seen plus a
// budget, which the drain after a pause at half the load stays within and a growing overload
// soon passes, and in any case after kRideOutBudgets budgets; then the levels above apply again.
//
// A slower machine. Now and then the host takes a CPU away and the thread on it held nothing:
// the other CPU goes on alone, the output slows without standing still, and at half the load one
// CPU is about what the stream needs, so the backlog grows for as long as the CPU is gone (a
// 100 ms loss grew it past 20 ms in runs on 2026-12-21, docs/speed.md). In a calm, when the
// producer says the machine is slower (the output over the last budget delivered less than the
// calm's arrivals, and the arrivals did not rise) while a backlog builds (past a quarter of the
// budget), the level is kSlowedBudgets budgets, and the graph gets the pause's room, until the
// backlog is young again: the CPU that comes back speeds the output up before the backlog has
// drained. An overload that begins in a calm comes with more arrivals and is shed at the calm's
// level.
//
// Promises: pure bookkeeping on the times it is given (nanoseconds on one clock, in order); no
// clock, no thread safety (the producer's, under its lock).
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>

#include <evdenoise/denoiser.hpp>  // ShedEpisode::RideEnd: the rule says how a ride ended, an episode reports it

namespace evd {

class ShedRule {
 public:
  explicit ShedRule(std::int64_t budget_ns) : budget_ns_(budget_ns) {}

  // Something the stream passes through (the output, the source) has been held up for `for_ns`
  // at `now_ns`.
  void held_up(std::int64_t for_ns, std::int64_t now_ns) {
    seen(now_ns);
    if (riding_out_) {
      longest_hold_ns_ = std::max(longest_hold_ns_, for_ns);
      return;
    }
    if (for_ns <= budget_ns_ / 4 || !calm(now_ns)) return;
    riding_out_ = true;
    ride_began_ns_ = now_ns;
    longest_hold_ns_ = for_ns;
  }
  // Whether a pause is being ridden out (the graph then gets more room: the pause's backlog).
  bool riding_out() const { return riding_out_; }

  // Whether a backlog whose oldest undecided chunk has waited `age_ns` is shed at `now_ns`.
  // What the producer sees of the machine, before it asks sheds(): whether the output is behind the
  // calm's arrivals with the arrivals not risen, and the backlog's age.
  void machine(bool slower, std::int64_t age_ns, std::int64_t now_ns) {
    seen(now_ns);
    if (age_ns <= budget_ns_ / 4 || !calm(now_ns)) slower_ = false;
    else if (slower) slower_ = true;
  }
  // A slower machine's backlog is being waited for (the graph then gets the pause's room too).
  bool waiting_for_slower() const { return slower_; }

  bool sheds(std::int64_t age_ns, std::int64_t now_ns) {
    seen(now_ns);
    last_ = {};
    if (riding_out_) {
      // Drained: young again, a budget on at least (a late source's burst comes after the pause
      // is seen, while the backlog is still young).
      const bool drained = age_ns <= budget_ns_ / 4 && now_ns - ride_began_ns_ >= budget_ns_;
      const std::int64_t age_limit = std::min(kRideOutBudgets * budget_ns_, longest_hold_ns_ + budget_ns_);
      const bool too_old = age_ns > age_limit, too_long = now_ns - ride_began_ns_ > kRideOutBudgets * budget_ns_;
      if (!drained && !too_old && !too_long) return false;
      riding_out_ = false;
      last_.ride_ended = too_old ? RideEnd::too_old : too_long ? RideEnd::too_long : RideEnd::drained;
    }
    last_.calm = calm(now_ns);
    const bool shedding_lately = now_ns - last_shed_ns_ <= kMemoryInBudgets * budget_ns_;
    last_.slowed = last_.calm && slower_;
    last_.level_ns = last_.slowed ? kSlowedBudgets * budget_ns_ : last_.calm ? budget_ns_ : shedding_lately ? budget_ns_ / 2 : budget_ns_ / 4 * 3;
    return age_ns > last_.level_ns;
  }
  // What the last sheds() compared: the level the age was held to (0 while a pause was ridden
  // out), whether it was a calm's (and a slower machine's), and whether a ride ended in that call and why.
  using RideEnd = ShedEpisode::RideEnd;
  struct Verdict {
    std::int64_t level_ns = 0;
    bool calm = false, slowed = false;
    RideEnd ride_ended = RideEnd::none;
  };
  const Verdict& last_verdict() const { return last_; }
  // Something was shed at `now_ns` (by this rule or for any other reason, such as a full graph).
  void shed_at(std::int64_t now_ns) { last_shed_ns_ = now_ns; }

  static constexpr std::int64_t kMemoryInBudgets = 5;
  static constexpr std::int64_t kCalmInBudgets = 50;
  static constexpr std::int64_t kRideOutBudgets = 15;
  static constexpr std::int64_t kSlowedBudgets = 3;

 private:
  // Far enough back that no difference to it overflows, and every test against it is false.
  static constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::min() / 2;
  // Nothing shed for kCalmInBudgets budgets, and as long watched.
  bool calm(std::int64_t now_ns) const { return now_ns - std::max(last_shed_ns_, first_seen_ns_) > kCalmInBudgets * budget_ns_; }
  void seen(std::int64_t now_ns) {
    if (first_seen_ns_ == kNever) first_seen_ns_ = now_ns;
  }
  std::int64_t budget_ns_;
  std::int64_t last_shed_ns_ = kNever;
  std::int64_t first_seen_ns_ = kNever;
  bool riding_out_ = false, slower_ = false;
  std::int64_t ride_began_ns_ = 0, longest_hold_ns_ = 0;
  Verdict last_;
};

}  // namespace evd
