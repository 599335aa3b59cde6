// The definition of an event's local volume (SYSTEM.md, The model), computed by scanning the
// whole stream: what the index must return exactly.
#pragma once

#include <algorithm>
#include <cstdlib>
#include <random>
#include <vector>

#include "stages/neighbourhood_index.hpp"

namespace evd::test {

inline std::vector<Neighbour> brute_force_neighbours(const std::vector<Event>& events, std::size_t i, const Window& w) {
  std::vector<std::size_t> inside;
  const Event& e = events[i];
  for (std::size_t j = 0; j < i; ++j) {
    const Event& n = events[j];
    if (std::abs(n.x - e.x) <= w.L && std::abs(n.y - e.y) <= w.L && n.t >= e.t - w.T_us) inside.push_back(j);
  }
  // Latest first; equal times: later in the stream first.
  std::sort(inside.begin(), inside.end(), [&](std::size_t a, std::size_t b) { return events[a].t != events[b].t ? events[a].t > events[b].t : a > b; });
  if (inside.size() > static_cast<std::size_t>(w.N_max - 1)) inside.resize(static_cast<std::size_t>(w.N_max - 1));
  std::vector<Neighbour> all;
  for (const std::size_t j : inside)
    all.push_back({events[j].t, static_cast<std::int16_t>(events[j].x - e.x), static_cast<std::int16_t>(events[j].y - e.y),
                   static_cast<std::uint8_t>(events[j].p & 1)});
  return all;
}

// Dense random events on a small sensor: many on tile borders and corners, many equal times.
inline std::vector<Event> crowded_stream(const Geometry& g, std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> xd(0, g.width - 1), yd(0, g.height - 1), pick(0, 9), step(0, 400);
  std::vector<Event> out;
  std::int64_t t = 1000;
  for (std::size_t i = 0; i < n; ++i) {
    if (pick(rng) > 2) t += step(rng);  // 30 % share the previous timestamp
    int x = xd(rng), y = yd(rng);
    const int r = pick(rng);
    if (r == 0) x = (x / 8) * 8;                      // on a tile border (widths 8, 16, 32 divide this)
    if (r == 1) x = (x / 8) * 8 + 7 < g.width ? (x / 8) * 8 + 7 : x;
    if (r == 2) x = g.width - 1, y = pick(rng) < 5 ? 0 : g.height - 1;  // right corners
    if (r == 3) x = 0, y = pick(rng) < 5 ? 0 : g.height - 1;             // left corners
    out.push_back(Event{t, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), static_cast<std::uint8_t>(r & 1)});
  }
  return out;
}

}  // namespace evd::test
