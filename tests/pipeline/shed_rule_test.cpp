// The shed rule (pipeline/shed_rule.hpp): three quarters of the budget while nothing was shed
// lately, half of it for five budgets after anything was; a pause in a calm ridden out.
#include <gtest/gtest.h>

#include "pipeline/shed_rule.hpp"

namespace evd {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(ShedRule, APauseIsShedAtThreeQuartersOfTheBudgetAndAnOverloadAtHalf) {
  ShedRule rule(20 * kMs);
  // Nothing shed yet: a backlog 14 ms old (a pause of the machine at half the load) is left to the
  // model; past 15 ms it is shed.
  EXPECT_FALSE(rule.sheds(14 * kMs, 1000 * kMs));
  EXPECT_FALSE(rule.sheds(15 * kMs, 1000 * kMs));
  EXPECT_TRUE(rule.sheds(15 * kMs + 1, 1000 * kMs));
  // Once something is shed, half the budget sheds, for five budgets (100 ms) after the last shed.
  rule.shed_at(1000 * kMs);
  EXPECT_TRUE(rule.sheds(10 * kMs + 1, 1000 * kMs));
  EXPECT_FALSE(rule.sheds(10 * kMs, 1000 * kMs));
  EXPECT_TRUE(rule.sheds(11 * kMs, 1100 * kMs));
  EXPECT_FALSE(rule.sheds(11 * kMs, 1100 * kMs + 1));
  // A sustained overload sheds on and on, so the half stays.
  rule.shed_at(1090 * kMs);
  EXPECT_TRUE(rule.sheds(11 * kMs, 1150 * kMs));
  // An empty backlog is never shed.
  EXPECT_FALSE(rule.sheds(0, 1150 * kMs));
}

TEST(ShedRule, ScalesWithTheBudget) {
  ShedRule rule(std::int64_t{3600} * 1000 * kMs);  // an hour
  EXPECT_FALSE(rule.sheds(2000 * 1000 * kMs, 0));
  EXPECT_TRUE(rule.sheds(2701 * 1000 * kMs, 0));
  rule.shed_at(0);
  EXPECT_TRUE(rule.sheds(1801 * 1000 * kMs, 5 * std::int64_t{3600} * 1000 * kMs));
}

TEST(ShedRule, APauseInACalmIsRiddenOutUntilTheBacklogIsYoungAgain) {
  ShedRule rule(20 * kMs);
  EXPECT_FALSE(rule.sheds(0, 0));  // watched from time 0
  // Within the first second watched: no calm yet.
  rule.held_up(50 * kMs, 1000 * kMs);
  EXPECT_FALSE(rule.riding_out());
  // Held up for a quarter of the budget: not a pause.
  rule.held_up(5 * kMs, 1001 * kMs);
  EXPECT_FALSE(rule.riding_out());
  rule.held_up(5 * kMs + 1, 1001 * kMs);
  ASSERT_TRUE(rule.riding_out());
  // Young at first (a late source's burst comes after the pause is seen): still riding.
  EXPECT_FALSE(rule.sheds(2 * kMs, 1002 * kMs));
  EXPECT_TRUE(rule.riding_out());
  // The output stands still for 100 ms; the backlog, as old, is the model's.
  rule.held_up(100 * kMs, 1101 * kMs);
  EXPECT_FALSE(rule.sheds(101 * kMs, 1101 * kMs));
  // The drain after it, within the longest hold and a budget.
  EXPECT_FALSE(rule.sheds(120 * kMs, 1150 * kMs));
  // Young again: the ride is over, and the levels apply (in a calm, the whole budget).
  EXPECT_FALSE(rule.sheds(5 * kMs, 1200 * kMs));
  EXPECT_FALSE(rule.riding_out());
  EXPECT_FALSE(rule.sheds(20 * kMs, 1201 * kMs));
  EXPECT_TRUE(rule.sheds(20 * kMs + 1, 1201 * kMs));
}

TEST(ShedRule, InACalmABacklogIsShedOnceItHasWaitedTheWholeBudget) {
  ShedRule rule(20 * kMs);
  // Watched from 0: for the first second no calm yet, and three quarters apply.
  EXPECT_TRUE(rule.sheds(16 * kMs, 0));
  EXPECT_TRUE(rule.sheds(16 * kMs, 1000 * kMs));
  // Then a calm: the whole budget.
  EXPECT_FALSE(rule.sheds(20 * kMs, 1000 * kMs + 1));
  EXPECT_TRUE(rule.sheds(20 * kMs + 1, 1000 * kMs + 1));
  // Once something is shed, the calm is over for a second: half the budget, then three quarters.
  rule.shed_at(2000 * kMs);
  EXPECT_TRUE(rule.sheds(11 * kMs, 2100 * kMs));
  EXPECT_TRUE(rule.sheds(16 * kMs, 2500 * kMs));
  EXPECT_FALSE(rule.sheds(16 * kMs, 3000 * kMs + 1));
}

TEST(ShedRule, ARideEndsWhenTheBacklogOutgrowsTheHoldByABudget) {
  // A growing overload whose source came 8 ms late: shed once 28 ms old.
  ShedRule rule(20 * kMs);
  EXPECT_FALSE(rule.sheds(0, 0));
  rule.held_up(8 * kMs, 2000 * kMs);
  ASSERT_TRUE(rule.riding_out());
  EXPECT_FALSE(rule.sheds(28 * kMs, 2020 * kMs));
  EXPECT_TRUE(rule.sheds(28 * kMs + 1, 2021 * kMs));
  EXPECT_FALSE(rule.riding_out());
  // The verdict says why: the ride ended on age, and a calm's level applied after it.
  EXPECT_EQ(rule.last_verdict().ride_ended, ShedRule::RideEnd::too_old);
  EXPECT_TRUE(rule.last_verdict().calm);
  EXPECT_EQ(rule.last_verdict().level_ns, 20 * kMs);
}

TEST(ShedRule, TheVerdictNamesTheLevelItApplied) {
  ShedRule rule(20 * kMs);
  EXPECT_FALSE(rule.sheds(0, 0));
  EXPECT_FALSE(rule.last_verdict().calm);
  EXPECT_EQ(rule.last_verdict().level_ns, 15 * kMs);
  EXPECT_EQ(rule.last_verdict().ride_ended, ShedRule::RideEnd::none);
  rule.shed_at(10 * kMs);
  EXPECT_TRUE(rule.sheds(11 * kMs, 20 * kMs));
  EXPECT_EQ(rule.last_verdict().level_ns, 10 * kMs);
  // While a pause is ridden out no level applies.
  EXPECT_FALSE(rule.sheds(0, 5000 * kMs));
  rule.held_up(30 * kMs, 5000 * kMs);
  ASSERT_TRUE(rule.riding_out());
  EXPECT_FALSE(rule.sheds(40 * kMs, 5010 * kMs));
  EXPECT_EQ(rule.last_verdict().level_ns, 0);
  // Fifteen budgets on, the ride ends on time.
  EXPECT_TRUE(rule.sheds(49 * kMs, 5301 * kMs));
  EXPECT_EQ(rule.last_verdict().ride_ended, ShedRule::RideEnd::too_long);
}

TEST(ShedRule, ARideEndsAfterFifteenBudgets) {
  ShedRule rule(20 * kMs);
  EXPECT_FALSE(rule.sheds(0, 0));
  rule.held_up(400 * kMs, 2000 * kMs);
  EXPECT_FALSE(rule.sheds(290 * kMs, 2300 * kMs));
  EXPECT_TRUE(rule.sheds(290 * kMs, 2300 * kMs + 1));
  // However long the hold, an age past fifteen budgets is shed.
  ShedRule aged(20 * kMs);
  EXPECT_FALSE(aged.sheds(0, 0));
  aged.held_up(400 * kMs, 2000 * kMs);
  EXPECT_FALSE(aged.sheds(300 * kMs, 2010 * kMs));
  EXPECT_TRUE(aged.sheds(300 * kMs + 1, 2010 * kMs));
}

TEST(ShedRule, InACalmASlowerMachineIsGivenThreeBudgetsUntilTheBacklogIsYoungAgain) {
  ShedRule rule(20 * kMs);
  EXPECT_FALSE(rule.sheds(0, 0));
  // Not yet a calm: the producer's word changes nothing.
  rule.machine(true, 16 * kMs, 500 * kMs);
  EXPECT_FALSE(rule.waiting_for_slower());
  EXPECT_TRUE(rule.sheds(16 * kMs, 500 * kMs));
  // In a calm, with a backlog building past a quarter of the budget: three budgets.
  ShedRule calm(20 * kMs);
  EXPECT_FALSE(calm.sheds(0, 0));
  calm.machine(true, 5 * kMs, 2000 * kMs);
  EXPECT_FALSE(calm.waiting_for_slower());
  calm.machine(true, 6 * kMs, 2000 * kMs);
  ASSERT_TRUE(calm.waiting_for_slower());
  EXPECT_FALSE(calm.sheds(60 * kMs, 2000 * kMs));
  EXPECT_TRUE(calm.last_verdict().slowed);
  EXPECT_EQ(calm.last_verdict().level_ns, 60 * kMs);
  // The machine faster again but the backlog not yet drained: still three budgets.
  calm.machine(false, 40 * kMs, 2050 * kMs);
  EXPECT_TRUE(calm.waiting_for_slower());
  EXPECT_FALSE(calm.sheds(40 * kMs, 2050 * kMs));
  EXPECT_TRUE(calm.sheds(60 * kMs + 1, 2051 * kMs));
  // Young again: the calm's level.
  ShedRule drains(20 * kMs);
  EXPECT_FALSE(drains.sheds(0, 0));
  drains.machine(true, 30 * kMs, 2000 * kMs);
  drains.machine(false, 5 * kMs, 2100 * kMs);
  EXPECT_FALSE(drains.waiting_for_slower());
  EXPECT_TRUE(drains.sheds(20 * kMs + 1, 2100 * kMs));
}

TEST(ShedRule, APauseDuringAnOverloadIsShed) {
  ShedRule rule(20 * kMs);
  EXPECT_FALSE(rule.sheds(0, 0));
  rule.shed_at(1000 * kMs);
  // Within fifty budgets (a second) of the last shed: no calm, no ride.
  rule.held_up(50 * kMs, 2000 * kMs);
  EXPECT_FALSE(rule.riding_out());
  EXPECT_TRUE(rule.sheds(16 * kMs, 2000 * kMs));
  // A moment later: calm again.
  rule.held_up(50 * kMs, 2000 * kMs + 1);
  EXPECT_TRUE(rule.riding_out());
}

}  // namespace
}  // namespace evd
