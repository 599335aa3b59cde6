// The classical filters on hand-built event sequences that sit on both sides of each test: the
// time window edge (strict: dt - 1 supports, dt does not), the sensor border and corners (the
// last row and column), polarity, sub-sampling group edges, Yang's hot-pixel step, the hot-pixel
// filter's learning, chains, and spec errors.
#include <gtest/gtest.h>

#include <evdenoise/event_filter.hpp>
#include "stages/filters/refractory.hpp"
#include "stages/filters/hotpixel.hpp"

namespace evd {
namespace {

const Geometry kG{10, 8};

Event ev(std::int64_t t, int x, int y, int p = 1) { return Event{t, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), static_cast<std::uint8_t>(p)}; }

// The keep flags of running `spec` over `events`.
std::vector<int> keeps(const std::string& spec, const std::vector<Event>& events) {
  auto f = make_filter(spec, kG);
  std::vector<Decision> d(events.size());
  f->decide(events, d);
  std::vector<int> out;
  for (const auto& x : d) out.push_back(x.keep);
  return out;
}

TEST(Filters, BafTimeWindowIsStrict) {
  // A supporter at t = 0, then the test event dt - 1 or dt later.
  EXPECT_EQ(keeps("baf:dt=1000", {ev(0, 4, 4), ev(999, 5, 4)}), (std::vector<int>{0, 1}));
  EXPECT_EQ(keeps("baf:dt=1000", {ev(0, 4, 4), ev(1000, 5, 4)}), (std::vector<int>{0, 0}));
  EXPECT_EQ(keeps("nnb", {ev(0, 4, 4), ev(999, 5, 5)}), (std::vector<int>{0, 1}));  // 1 ms, diagonal
  EXPECT_EQ(keeps("nnb", {ev(0, 4, 4), ev(500, 6, 4)}), (std::vector<int>{0, 0}));  // two columns away
  EXPECT_EQ(keeps("baf", {ev(0, 4, 4), ev(10, 4, 4)}), (std::vector<int>{0, 0}));   // own pixel: no support
}

TEST(Filters, NeighbourTimesSurviveTheMovingTimeBase) {
  // The grids hold 32-bit offsets from a base that moves when a time strays 2^30 us from it.
  const std::int64_t far = std::int64_t{1} << 40;  // 12.7 days in
  EXPECT_EQ(keeps("baf:dt=1000", {ev(far, 4, 4), ev(far + 999, 5, 4)}), (std::vector<int>{0, 1}));
  EXPECT_EQ(keeps("baf:dt=1000", {ev(far, 4, 4), ev(far + 1000, 5, 4)}), (std::vector<int>{0, 0}));
  // A supporter just before the base moves still supports just after it.
  const std::int64_t edge = (std::int64_t{1} << 30) - 1;
  EXPECT_EQ(keeps("baf:dt=1000", {ev(edge - 10, 4, 4), ev(edge + 10, 5, 4)}), (std::vector<int>{0, 1}));
  // Long silence: a neighbour 2^31 us ago does not support, however the offsets were clamped.
  EXPECT_EQ(keeps("baf:dt=1000", {ev(0, 4, 4), ev(std::int64_t{1} << 31, 5, 4)}), (std::vector<int>{0, 0}));
  // A step back in time (invalid input the filter still has to survive): the later neighbour
  // counts as recent, as t - t_past < dt holds for any negative difference.
  EXPECT_EQ(keeps("baf:dt=1000", {ev(far, 4, 4), ev(5, 5, 4)}), (std::vector<int>{0, 1}));
  EXPECT_EQ(keeps("stcf:k=1,dt=1000", {ev(far, 4, 4), ev(far + 10, 5, 4, 1), ev(far + 20, 6, 4, 1)}), (std::vector<int>{0, 1, 1}));
}

TEST(Filters, NeighbourhoodsReachTheLastRowAndColumnAndNoFurther) {
  // Corners: (9,7) supported by (8,6) and (9,6); (0,0) by (1,1).
  EXPECT_EQ(keeps("nnb", {ev(0, 8, 6), ev(10, 9, 7)}), (std::vector<int>{0, 1}));
  EXPECT_EQ(keeps("nnb", {ev(0, 9, 6), ev(10, 9, 7)}), (std::vector<int>{0, 1}));
  EXPECT_EQ(keeps("nnb", {ev(0, 1, 1), ev(10, 0, 0)}), (std::vector<int>{0, 1}));
  EXPECT_EQ(keeps("nnb", {ev(0, 9, 0), ev(10, 9, 1)}), (std::vector<int>{0, 1}));  // last column, first row
  // No wrap-around: the far end of the same row does not support.
  EXPECT_EQ(keeps("nnb", {ev(0, 0, 3), ev(10, 9, 3)}), (std::vector<int>{0, 0}));
  // Events outside the sensor: invalid, not kept, no state.
  auto f = make_filter("nnb", kG);
  std::vector<Decision> d(2);
  const std::vector<Event> outside{ev(0, 10, 3), ev(10, 9, 3)};
  f->decide(outside, d);
  EXPECT_EQ(d[0].valid, 0);
  EXPECT_EQ(d[1].keep, 0);
}

TEST(Filters, StcfCountsSupportersOfTheSamePolarity) {
  const std::vector<Event> two_on{ev(0, 3, 3, 1), ev(5, 5, 3, 1), ev(10, 4, 3, 1)};
  EXPECT_EQ(keeps("stcf:k=2,dt=1000", two_on)[2], 1);
  EXPECT_EQ(keeps("stcf:k=3,dt=1000", two_on)[2], 0);
  const std::vector<Event> mixed{ev(0, 3, 3, 0), ev(5, 5, 3, 1), ev(10, 4, 3, 1)};
  EXPECT_EQ(keeps("stcf:k=2,dt=1000", mixed)[2], 0);             // one supporter has the other polarity
  EXPECT_EQ(keeps("stcf:k=2,dt=1000,polarity=0", mixed)[2], 1);  // unless polarity is ignored
  EXPECT_EQ(keeps("stcf:k=2,dt=1000,radius=2", {ev(0, 2, 3), ev(5, 6, 3), ev(10, 4, 3)})[2], 1);  // 5x5 reaches 2 away
}

TEST(Filters, LiuGroupEdges) {
  // S = 1: 2x2 groups. (1,1) and (2,1) are in neighbouring groups; (1,1) and (4,1) are not.
  EXPECT_EQ(keeps("liu:s=1,dt=1000", {ev(0, 1, 1), ev(10, 2, 1)})[1], 1);
  EXPECT_EQ(keeps("liu:s=1,dt=1000", {ev(0, 1, 1), ev(10, 4, 1)})[1], 0);
  EXPECT_EQ(keeps("liu:s=1,dt=1000", {ev(0, 0, 0), ev(10, 1, 1)})[1], 1);  // the same group counts
  // S = 2: 4x4 groups; (3,3) and (8,3): groups 0 and 2, not neighbours; (7,3): group 1.
  EXPECT_EQ(keeps("liu:s=2,dt=1000", {ev(0, 3, 3), ev(10, 8, 3)})[1], 0);
  EXPECT_EQ(keeps("liu:s=2,dt=1000", {ev(0, 3, 3), ev(10, 7, 3)})[1], 1);
  // The last, partial group of the 10-wide sensor (columns 8, 9) is reachable.
  EXPECT_EQ(keeps("liu:s=2,dt=1000", {ev(0, 9, 7), ev(10, 7, 7)})[1], 1);
  EXPECT_EQ(keeps("liu:s=1,dt=1000", {ev(0, 1, 1), ev(1000, 2, 1)})[1], 0);  // strict in time
}

TEST(Filters, KhodamoradiRowAndColumnMemories) {
  EXPECT_EQ(keeps("khodamoradi", {ev(0, 4, 4), ev(10, 5, 5)})[1], 1);   // adjacent column, adjacent row
  EXPECT_EQ(keeps("khodamoradi", {ev(0, 4, 4), ev(10, 4, 6)})[1], 0);   // own column, two rows away
  EXPECT_EQ(keeps("khodamoradi", {ev(0, 4, 4), ev(10, 6, 4)})[1], 0);   // own row, two columns away
  // Only the last event of a column is remembered: a later event elsewhere in column 4 hides (4,4).
  EXPECT_EQ(keeps("khodamoradi", {ev(0, 4, 4), ev(5, 4, 0), ev(10, 5, 4)})[2], 1);  // but row 4 still holds (4,4)
  EXPECT_EQ(keeps("khodamoradi", {ev(0, 4, 4), ev(5, 4, 0), ev(6, 0, 4), ev(10, 5, 5)})[3], 0);
  EXPECT_EQ(keeps("khodamoradi", {ev(0, 9, 7), ev(10, 8, 6)})[1], 1);   // corner
}

TEST(Filters, YangDensityAndItsHotPixelStep) {
  // Three supporters in the 5x5 window within 5 ms: kept.
  EXPECT_EQ(keeps("yang", {ev(0, 2, 3), ev(1, 4, 4), ev(2, 6, 7), ev(10, 4, 5)})[3], 1);
  EXPECT_EQ(keeps("yang", {ev(0, 1, 3), ev(1, 4, 4), ev(2, 6, 7), ev(10, 4, 5)})[3], 0);  // (1,3) is 3 columns away
  // Two only: removed.
  EXPECT_EQ(keeps("yang", {ev(0, 2, 3), ev(1, 4, 4), ev(10, 4, 5)})[2], 0);
  // Three, but all from the event's own pixel: the hot-pixel step removes it.
  EXPECT_EQ(keeps("yang", {ev(0, 4, 4), ev(1, 4, 4), ev(2, 4, 4), ev(10, 4, 4)})[3], 0);
  // Own pixel plus one other: density reached and not only own support.
  EXPECT_EQ(keeps("yang", {ev(0, 4, 4), ev(1, 4, 4), ev(2, 5, 5), ev(10, 4, 4)})[3], 1);
  EXPECT_EQ(keeps("yang", {ev(0, 2, 3), ev(1, 4, 4), ev(2, 6, 7), ev(5000, 4, 5)})[3], 0);  // strict 5 ms
}

TEST(Filters, RefractoryAndLearntHotPixels) {
  EXPECT_EQ(keeps("refractory:period=100", {ev(0, 1, 1), ev(99, 1, 1), ev(199, 1, 1), ev(200, 2, 1)}), (std::vector<int>{1, 0, 1, 1}));
  HotPixelFilter hot(kG, 1000, 3);
  std::vector<Event> events{ev(0, 5, 5), ev(10, 5, 5), ev(20, 5, 5), ev(30, 1, 1), ev(999, 1, 1), ev(1000, 5, 5), ev(1001, 1, 1)};
  std::vector<Decision> d(events.size());
  hot.decide(events, d);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(d[static_cast<std::size_t>(i)].keep, 1) << "learning: event " << i;
  EXPECT_EQ(d[5].keep, 0);  // (5,5) fired 3 times while learning
  EXPECT_EQ(d[6].keep, 1);  // (1,1) only twice
  ASSERT_EQ(hot.hot_pixels().size(), 1u);
  EXPECT_EQ(hot.hot_pixels()[0], 5u * 10u + 5u);
}

TEST(Filters, ChainsSeeOnlyWhatTheFirstKeptAndSpecsAreChecked) {
  // Refractory removes the second event at (4,4); NNb then sees (4,4)@0 and (5,4)@50 only.
  const auto k = keeps("refractory:period=100,nnb", {ev(0, 4, 4), ev(10, 4, 4), ev(50, 5, 4)});
  EXPECT_EQ(k, (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(make_filter("hotpixel,stcf:k=3,dt=2000", kG)->describe(), "hotpixel:learn=1000000,min_events=10000,stcf:radius=1,dt=2000,k=3,polarity=1");
  EXPECT_THROW(make_filter("median", kG), std::invalid_argument);
  EXPECT_THROW(make_filter("baf:tau=5", kG), std::invalid_argument);
  EXPECT_THROW(make_filter("baf:dt=fast", kG), std::invalid_argument);
  EXPECT_THROW(make_filter("dt=5", kG), std::invalid_argument);
  EXPECT_THROW(make_filter("stcf:k=9", kG), std::invalid_argument);  // a 3x3 has 8 neighbours
  EXPECT_THROW(make_filter("baf,", kG), std::invalid_argument);
}

// The one tokenizer of specs, which make_filter and eval's method lists share.
TEST(Filters, SpecsSplitIntoTheirFiltersWithTheirParameters) {
  EXPECT_EQ(split_filter_chain("hotpixel,stcf:k=3,dt=2000"), (std::vector<std::string>{"hotpixel", "stcf:k=3,dt=2000"}));
  EXPECT_EQ(split_filter_chain("liu:s=1,liu:s=2,nnb"), (std::vector<std::string>{"liu:s=1", "liu:s=2", "nnb"}));
  EXPECT_EQ(split_filter_chain("hotpixel+stcf:k=3,dt=5"), (std::vector<std::string>{"hotpixel+stcf:k=3,dt=5"}));
  EXPECT_EQ(split_filter_chain("nnb,dt=5,baf"), (std::vector<std::string>{"nnb:dt=5", "baf"}));
  EXPECT_THROW(split_filter_chain("dt=5,baf"), std::invalid_argument);
  EXPECT_THROW(split_filter_chain("baf,,nnb"), std::invalid_argument);
}

}  // namespace
}  // namespace evd
