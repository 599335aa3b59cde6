// The one time scheme of the per-pixel stores: offsets in range, the base moved to the middle,
// "never" kept, what falls off the range read as never, and time differences kept exactly.
#include <gtest/gtest.h>

#include <vector>

#include "stages/time_base.hpp"

namespace evd {
namespace {

TEST(TimeBase, OffsetsStayInRangeAndDifferencesSurviveAMove) {
  TimeBase time;
  std::vector<std::int32_t> stored;
  const auto shift = [&](std::int64_t delta) {
    for (auto& v : stored) v = TimeBase::shifted(v, delta);
  };
  stored.push_back(TimeBase::kNever);
  stored.push_back(time.offset_of(1'000, shift));
  EXPECT_EQ(stored[1], 1'000);  // no move inside the first range
  const std::int64_t later = TimeBase::kRange + 5'000;
  const std::int32_t now = time.offset_of(later, shift);  // moves the base to put `later` mid-range
  EXPECT_EQ(now, TimeBase::kRange / 2);
  EXPECT_EQ(time.base(), later - TimeBase::kRange / 2);
  EXPECT_EQ(stored[0], TimeBase::kNever);
  EXPECT_EQ(now - stored[1], later - 1'000);  // the age is the true age
  stored.push_back(now);
  const std::int64_t much_later = later + 3 * TimeBase::kRange;
  const std::int32_t then = time.offset_of(much_later, shift);
  EXPECT_EQ(stored[1], TimeBase::kNever);  // more than the range back: never
  EXPECT_EQ(stored[2], TimeBase::kNever);
  EXPECT_GE(then, 0);
  EXPECT_LT(then, TimeBase::kRange);
  // A step back far enough moves the base back; what is then beyond the range end is clamped.
  stored.assign({then});
  const std::int32_t back = time.offset_of(much_later - TimeBase::kRange, shift);
  EXPECT_EQ(back, TimeBase::kRange / 2);
  EXPECT_EQ(stored[0], TimeBase::kRange - 1);
  EXPECT_EQ(time.peek(time.base() - 10), 0);
  EXPECT_EQ(time.peek(time.base() + 2 * TimeBase::kRange), TimeBase::kRange - 1);
}

}  // namespace
}  // namespace evd
