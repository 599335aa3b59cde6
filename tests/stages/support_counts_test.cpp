// The support counts (stages/support_counts.hpp): equal to a direct count over the events before
// each one, the same however the stream is cut into calls, blind to events outside the geometry,
// and refusing parameters out of range.
#include <gtest/gtest.h>

#include <map>
#include <tuple>

#include <random>

#include "stages/support_counts.hpp"
#include "tests/stages/brute_force.hpp"

namespace evd {
namespace {

std::vector<std::uint8_t> counts_of(const Geometry& g, const SupportCountParams& p, const std::vector<Event>& events, std::size_t call_size) {
  SupportCounter counter(g, p);
  std::vector<std::uint8_t> out(events.size() * p.windows());
  for (std::size_t i = 0; i < events.size(); i += call_size) {
    const std::size_t n = std::min(call_size, events.size() - i);
    counter.count(std::span<const Event>(events.data() + i, n), std::span<std::uint8_t>(out.data() + i * p.windows(), n * p.windows()));
  }
  return out;
}

TEST(SupportCounts, EqualADirectCountOverThePixelsLastEventsAndAnyCut) {
  const Geometry g{30, 20};
  const std::vector<Event> events = test::crowded_stream(g, 4000, 31);
  for (int radius = 1; radius <= 7; ++radius) {  // each square has code of its own
    const SupportCountParams p{radius, {1000, 10000, 100000}};
    const auto counts = counts_of(g, p, events, events.size());
    // Each pixel's last event of each polarity so far, kept directly.
    std::map<std::tuple<int, int, int>, std::int64_t> last;
    std::size_t nonzero = 0;
    for (std::size_t i = 0; i < events.size(); ++i) {
      const Event& e = events[i];
      for (std::size_t d = 0; d < p.windows(); ++d) {
        int expect = 0;
        for (int dy = -p.radius; dy <= p.radius; ++dy)
          for (int dx = -p.radius; dx <= p.radius; ++dx) {
            const auto it = last.find({e.x + dx, e.y + dy, e.p});
            if ((dx != 0 || dy != 0) && it != last.end()) expect += e.t - it->second < p.windows_us[d];
          }
        ASSERT_EQ(counts[i * p.windows() + d], expect) << "radius " << radius << " event " << i << " window " << d;
        nonzero += expect > 0;
      }
      last[{e.x, e.y, e.p}] = e.t;
    }
    EXPECT_GT(nonzero, events.size()) << "the stream should give support";
    EXPECT_EQ(counts_of(g, p, events, 1), counts);
    EXPECT_EQ(counts_of(g, p, events, 77), counts);
  }
}

TEST(SupportCounts, EventsOutsideTheGeometryCountZeroAndChangeNothing) {
  const Geometry g{10, 10};
  const SupportCountParams p{1, {1000}};
  const std::vector<Event> inside = {{0, 4, 4, 1}, {100, 5, 4, 1}, {200, 5, 5, 0}, {300, 4, 5, 1}};
  std::vector<Event> with_outside = inside;
  with_outside.insert(with_outside.begin() + 2, Event{150, 10, 4, 1});
  with_outside.insert(with_outside.begin() + 1, Event{50, -1, 4, 1});
  const auto a = counts_of(g, p, inside, 4);
  const auto b = counts_of(g, p, with_outside, 4);
  EXPECT_EQ(a, (std::vector<std::uint8_t>{0, 1, 0, 2}));  // (5,5) is OFF: no ON neighbour counts for it
  EXPECT_EQ(b, (std::vector<std::uint8_t>{0, 0, 1, 0, 0, 2}));
}

TEST(SupportCounts, RefusesParametersOutOfRange) {
  const Geometry g{10, 10};
  EXPECT_THROW(SupportCounter(g, SupportCountParams{}), std::invalid_argument);
  EXPECT_THROW(SupportCounter(g, SupportCountParams{0, {1000}}), std::invalid_argument);
  EXPECT_THROW(SupportCounter(g, SupportCountParams{8, {1000}}), std::invalid_argument);
  EXPECT_THROW(SupportCounter(g, SupportCountParams{2, {1000, 1000}}), std::invalid_argument);
  EXPECT_THROW(SupportCounter(g, SupportCountParams{2, {0}}), std::invalid_argument);
  SupportCounter counter(g, SupportCountParams{1, {1000, 2000}});
  std::vector<Event> one = {{0, 1, 1, 1}};
  std::vector<std::uint8_t> short_out(1);
  EXPECT_THROW(counter.count(one, short_out), std::invalid_argument);
}

}  // namespace
}  // namespace evd
