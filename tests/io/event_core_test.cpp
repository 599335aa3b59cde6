// The event core (event.hpp): layout, geometry, chunks with labels beside the events.
#include <gtest/gtest.h>

#include <evdenoise/event.hpp>
#include <evdenoise/summary.hpp>

namespace evd {
namespace {

TEST(EventCore, EventIsSixteenBytes) {
  EXPECT_EQ(sizeof(Event), 16u);
  EXPECT_EQ(offsetof(Event, t), 0u);
  EXPECT_EQ(offsetof(Event, x), 8u);
  EXPECT_EQ(offsetof(Event, y), 10u);
  EXPECT_EQ(offsetof(Event, p), 12u);
}

TEST(EventCore, GeometryParsesAndChecksBounds) {
  const Geometry g = parse_geometry("346x260");
  EXPECT_EQ(g, (Geometry{346, 260}));
  EXPECT_TRUE(g.contains(0, 0));
  EXPECT_TRUE(g.contains(345, 259));
  EXPECT_FALSE(g.contains(346, 0));
  EXPECT_FALSE(g.contains(0, 260));
  EXPECT_FALSE(g.contains(-1, 0));
  EXPECT_EQ(g.to_string(), "346x260");
  for (const char* bad : {"", "346", "x260", "346x", "0x10", "346x260x1", "-4x4", "40000x10"})
    EXPECT_THROW(parse_geometry(bad), std::invalid_argument) << bad;
}

TEST(EventCore, AppendKeepsLabelsOnlyWhenBothSidesHaveThem) {
  EventChunk a, b;
  b.events = {Event{1, 0, 0, 1}};
  b.labels = {kNoise};
  a.append(b);
  EXPECT_TRUE(a.has_labels());
  EventChunk unlabelled;
  unlabelled.events = {Event{2, 0, 0, 1}};
  a.append(unlabelled);
  EXPECT_FALSE(a.has_labels());
  EXPECT_EQ(a.size(), 2u);
}

TEST(EventCore, SummaryCountsRatesAndLabels) {
  EventChunk c;
  for (int i = 0; i < 10; ++i) {
    c.events.push_back(Event{1000 + i * 100, static_cast<std::int16_t>(i), static_cast<std::int16_t>(2 * i), static_cast<std::uint8_t>(i % 2)});
    c.labels.push_back(i < 3 ? kReal : kNoise);
  }
  StreamSummary s;
  s.add(c);
  EXPECT_EQ(s.events, 10u);
  EXPECT_EQ(s.on, 5u);
  EXPECT_EQ(s.duration_us(), 900);
  EXPECT_EQ(s.max_y, 18);
  EXPECT_EQ(s.label_real, 3u);
  EXPECT_EQ(s.labelled, 10u);
  EXPECT_EQ(s.peak_window_events, 10u);  // all within [1000, 2000)
}

}  // namespace
}  // namespace evd
