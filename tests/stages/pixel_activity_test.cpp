// Pixel activity (stages/pixel_activity.hpp): equal to a direct count over the pixel's and its
// busiest neighbour's earlier events in the current and the previous bin, for any cut of the stream;
// probes read without counting; events outside the sensor count nothing; a hot pixel stands out;
// scaled, the counts become the full window's at the pace seen, from the stream's first event on.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

#include "stages/pixel_activity.hpp"

namespace evd {
namespace {

TEST(PixelActivity, EqualsADirectCountOfTheLastTwoBinsForAnyCut) {
  const Geometry g{12, 9};
  const std::int64_t bin = 1000;
  std::mt19937_64 rng(3);
  std::uniform_int_distribution<int> x(-1, g.width), y(0, g.height - 1), step(0, 120);
  std::vector<Event> events;
  std::int64_t t = -2500;  // negative times too
  for (int i = 0; i < 4000; ++i) events.push_back(Event{t += step(rng), static_cast<std::int16_t>(x(rng)), static_cast<std::int16_t>(y(rng)), 1});
  const auto bin_of = [&](std::int64_t time) { return time >= 0 ? time / bin : -((-time + bin - 1) / bin); };
  const auto direct = [&](std::size_t i, int px, int py) {
    std::uint32_t n = 0;
    for (std::size_t j = 0; j < i; ++j)
      if (events[j].x == px && events[j].y == py && bin_of(events[j].t) >= bin_of(events[i].t) - 1) ++n;
    return n;
  };
  for (const std::size_t cut : {std::size_t{1}, std::size_t{37}, std::size_t{4000}}) {
    PixelActivity activity(g, bin);
    std::vector<float> own(events.size()), around(events.size());
    for (std::size_t i = 0; i < events.size(); i += cut) {
      const std::size_t n = std::min(cut, events.size() - i);
      activity.measure(std::span<const Event>(events).subspan(i, n), std::span<float>(own).subspan(i, n), std::span<float>(around).subspan(i, n));
    }
    for (std::size_t i = 0; i < events.size(); i += 7) {
      const Event& e = events[i];
      if (!g.contains(e.x, e.y)) {
        EXPECT_EQ(own[i], 0.f);
        continue;
      }
      ASSERT_EQ(own[i], static_cast<float>(direct(i, e.x, e.y))) << "event " << i << " cut " << cut;
      std::uint32_t busiest = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if ((dx || dy) && g.contains(e.x + dx, e.y + dy)) busiest = std::max(busiest, direct(i, e.x + dx, e.y + dy));
      ASSERT_EQ(around[i], static_cast<float>(busiest)) << "event " << i << " cut " << cut;
    }
  }
}

TEST(PixelActivity, ProbesReadWithoutCountingAndAHotPixelStandsOut) {
  const Geometry g{20, 20};
  PixelActivity activity(g, 100'000);
  std::vector<Event> events;
  for (int k = 0; k < 200; ++k) {
    events.push_back(Event{k * 1000, 10, 10, 1});  // 1 kHz at (10, 10)
    if (k % 20 == 0) events.push_back(Event{k * 1000 + 1, 11, 10, 0});  // its neighbour, 50 Hz
  }
  std::vector<float> own(events.size()), around(events.size());
  activity.measure(events, own, around);
  float probe_own = 0, probe_around = 0, again_own = 0, again_around = 0;
  activity.measure_probe(Event{199'500, 10, 10, 1}, probe_own, probe_around);
  activity.measure_probe(Event{199'500, 10, 10, 1}, again_own, again_around);
  EXPECT_EQ(probe_own, again_own);
  EXPECT_EQ(probe_own, 200.f);  // every event of the hot pixel in the two bins of 100 ms
  EXPECT_EQ(probe_around, 10.f);  // the busiest neighbour, (11, 10)
  EXPECT_GT(own.back() + 1, 8 * (around.back() + 1));
  EXPECT_THROW(PixelActivity(g, 0), std::invalid_argument);
  EXPECT_THROW(PixelActivity(Geometry{}, 10), std::invalid_argument);
}

// A probe later than the last event's bin reads what the window would hold at its own time: one
// bin on, the last event's bin as the previous one; two bins on, nothing.
TEST(PixelActivity, AProbeInALaterBinReadsTheWindowAtItsOwnTime) {
  const Geometry g{6, 6};
  PixelActivity activity(g, 1000);
  std::vector<Event> events;
  for (int k = 0; k < 5; ++k) events.push_back(Event{500 + k * 100, 2, 2, 1});   // bin 0: 5 events
  for (int k = 0; k < 3; ++k) events.push_back(Event{1200 + k * 100, 2, 2, 1});  // bin 1: 3 events
  events.push_back(Event{1300, 3, 2, 1});                                         // a neighbour, bin 1
  std::vector<float> own(events.size()), around(events.size());
  activity.measure(events, own, around);
  const auto probe = [&](std::int64_t t) {
    float o = 0, a = 0;
    activity.measure_probe(Event{t, 2, 2, 1}, o, a);
    return std::pair{o, a};
  };
  EXPECT_EQ(probe(1900), (std::pair{8.f, 1.f})) << "in the last event's bin: both bins";
  EXPECT_EQ(probe(2500), (std::pair{3.f, 1.f})) << "one bin on: only the last event's bin";
  EXPECT_EQ(probe(3100), (std::pair{0.f, 0.f})) << "two bins on: nothing";
  // The next event in a later bin turns the cells over as the probes saw it.
  std::vector<Event> later{Event{2500, 2, 2, 1}};
  std::vector<float> o(1), a(1);
  activity.measure(later, o, a);
  EXPECT_EQ(o[0], 3.f);
  EXPECT_EQ(a[0], 1.f);
}

TEST(PixelActivity, ScaledCountsAreTheFullWindowsAtThePaceSeen) {
  const Geometry g{8, 8};
  const std::int64_t bin = 100'000, floor = 5'000;
  // A pixel at 1 kHz from t = 1 s (the middle of a bin) and its neighbour at 100 Hz.
  std::vector<Event> events;
  for (int k = 0; k < 400; ++k) {
    events.push_back(Event{1'050'000 + k * 1000, 3, 3, 1});
    if (k % 10 == 5) events.push_back(Event{1'050'000 + k * 1000 + 1, 4, 3, 1});
  }
  PixelActivity raw(g, bin), scaled(g, bin, floor);
  std::vector<float> raw_own(events.size()), raw_around(events.size()), own(events.size()), around(events.size());
  raw.measure(events, raw_own, raw_around);
  scaled.measure(events, own, around);
  for (std::size_t i = 0; i < events.size(); ++i) {
    const std::int64_t t = events[i].t;
    const std::int64_t start = std::max<std::int64_t>(1'050'000, (t / bin - 1) * bin);
    const float scale = static_cast<float>(2 * bin) / static_cast<float>(std::max(t - start, floor));
    ASSERT_EQ(own[i], raw_own[i] * scale) << "event " << i;
    ASSERT_EQ(around[i], raw_around[i] * scale) << "event " << i;
  }
  // The hot pixel's event at 10 ms: its 10 before it, over 10 ms, make 200 in the window's 200 ms,
  // what it holds later on; raw, 10.
  const auto at_10ms = static_cast<std::size_t>(std::find_if(events.begin(), events.end(), [](const Event& e) { return e.t == 1'060'000; }) - events.begin());
  EXPECT_EQ(raw_own[at_10ms], 10.f);
  EXPECT_FLOAT_EQ(own[at_10ms], 200.f);
  EXPECT_NEAR(own.back(), 200.f, 2.f);
  // Within the floor: the count over the floor, not over the few microseconds covered.
  EXPECT_FLOAT_EQ(own[1], 1.f * 200'000 / 5'000);
  float probe_own = 0, probe_around = 0;
  scaled.measure_probe(Event{1'449'500, 3, 3, 1}, probe_own, probe_around);
  EXPECT_NEAR(probe_own, 200.f, 2.f);
  EXPECT_THROW(PixelActivity(g, bin, -1), std::invalid_argument);
}

}  // namespace
}  // namespace evd
