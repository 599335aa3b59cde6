// The spatiotemporal index of one shard: per pixel, a ring of its most recent events (time and
// stream position), enough to answer "the latest N_max - 1 earlier events within L pixels and T
// microseconds" exactly as a scan of the whole stream would (SYSTEM.md, The model: local volume).
//
// Promises: query() returns the neighbours latest first, ties in time broken by later stream
// position first, and only events inserted before the query; insert() must be called in stream
// order. A shard inserts every event it may be asked about: its own and those within L of its
// columns (halo copies).
#pragma once

#include <cstdint>
#include <vector>

#include "io/event.hpp"

namespace evd {

struct Window {
  int L = 2;                  // half-width in pixels
  std::int64_t T_us = 50'000; // depth in time, inclusive: t >= t_event - T
  int N_max = 10;             // nodes per graph, the event included
};

struct Neighbour {
  std::int64_t t;
  std::uint64_t seq;  // stream position
  std::int16_t dx, dy;
};

class NeighbourhoodIndex {
 public:
  NeighbourhoodIndex(const Geometry& geometry, const Window& window);

  void insert(const Event& e, std::uint64_t seq);
  // Appends to `out` (cleared first) the latest N_max - 1 neighbours of `e`, latest first.
  void query(const Event& e, std::vector<Neighbour>& out) const;

 private:
  Geometry geometry_;
  Window window_;
  int ring_;  // N_max - 1 entries per pixel, newest first
  // [pixel][ring_], newest first; empty entries hold a time older than any window reaches, so
  // that a query needs no per-pixel count.
  std::vector<std::int64_t> t_;
  std::vector<std::uint64_t> seq_;  // read only to break ties in time
  // Each pixel's newest time again, densely: a query scans these 25 (in a few cache lines that
  // stay in L2) and touches a pixel's ring only when it has something inside the window.
  std::vector<std::int64_t> newest_;
};

}  // namespace evd
