#include "pipeline/time_inside.hpp"

#include <gtest/gtest.h>

namespace evd {
namespace {

TEST(TimeInside, CountsTheOverlapOfEachCallWithTheStretch) {
  TimeInside t;
  EXPECT_EQ(t.inside(0, 100), 0);  // before the first call the thread was outside
  t.record(10, 20);
  t.record(50, 80);
  EXPECT_EQ(t.inside(0, 100), 40);
  EXPECT_EQ(t.inside(15, 100), 35);  // half of the first call, all of the second
  EXPECT_EQ(t.inside(20, 50), 0);    // between the calls
  EXPECT_EQ(t.inside(60, 90), 20);
  EXPECT_EQ(t.inside(85, 90), 0);
  EXPECT_EQ(t.inside(90, 90), 0);
}

TEST(TimeInside, NeverCountsMoreThanTheStretchItself) {
  TimeInside t;
  for (std::int64_t k = 0; k < 50; ++k) t.record(k * 10, k * 10 + 7);
  for (std::int64_t since = 0; since < 500; since += 3) {
    const std::int64_t in = t.inside(since, 500);
    EXPECT_GE(in, 0) << since;
    EXPECT_LE(in, 500 - since) << since;
  }
}

TEST(TimeInside, TimeBeforeTheCallsItForgotCountsAsInside) {
  TimeInside t(2);
  t.record(10, 20);
  t.record(30, 40);
  EXPECT_EQ(t.inside(0, 50), 20);  // nothing forgotten yet: before 10 the thread was outside
  t.record(60, 70);                // forgets [10, 20]
  EXPECT_EQ(t.inside(25, 100), 5 + 20);  // 25..30 is before what it remembers
  EXPECT_EQ(t.inside(0, 100), 30 + 20);  // 0..30 unknown, so inside; then [30,40] and [60,70]
}

}  // namespace
}  // namespace evd
