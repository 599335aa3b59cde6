// The shed rule (pipeline/shed_rule.hpp): three quarters of the budget while nothing was shed
// lately, half of it for five budgets after anything was.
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

}  // namespace
}  // namespace evd
