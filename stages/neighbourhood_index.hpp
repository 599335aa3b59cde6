// The spatiotemporal index of one shard: "the latest N_max - 1 earlier events within L pixels
// and T microseconds" of an event, exactly as a scan of the whole stream would give them
// (SYSTEM.md, The model: local volume).
//
// Promises: query() returns the neighbours latest first (equal times: later in the stream
// first), and only events inserted before the query. insert() must be called in stream order
// with times that never decrease (the pipeline clamps them); it throws std::invalid_argument
// otherwise. An index answers queries at the pixels of the columns it is given (all by default)
// and must be given every event within L of those columns.
#pragma once

#include <cstdint>
#include <vector>

#include <evdenoise/event.hpp>
#include "stages/time_base.hpp"

namespace evd {

struct Window {
  int L = 2;                  // half-width in pixels
  std::int64_t T_us = 50'000; // depth in time, inclusive: t >= t_event - T
  int N_max = 10;             // nodes per graph, the event included
};

struct Neighbour {
  std::int64_t t;
  std::int16_t dx, dy;
  std::uint8_t p;  // its polarity
};

class NeighbourhoodIndex {
 public:
  // `answered_columns[x]` says whether queries may come from column x; empty means all columns.
  NeighbourhoodIndex(const Geometry& geometry, const Window& window, std::vector<bool> answered_columns = {});

  void insert(const Event& e);
  // Appends to `out` (cleared first) the latest N_max - 1 neighbours of `e`, latest first.
  void query(const Event& e, std::vector<Neighbour>& out) const;
  // Asks the cache for what query(e) reads (no effect on any answer): a probe's pixel is random,
  // and its ring misses unless asked for some events before it.
  void prefetch_query(const Event& e) const;

 private:
  // Times are offsets from time_'s base (stages/time_base.hpp): 8-byte entries halve the memory
  // a ring takes, and the rings are what the cache holds.
  struct Entry {
    std::int32_t t;
    std::int16_t x;
    std::uint16_t y : 15, p : 1;  // the polarity bit beside the row keeps an entry at 8 bytes
  };
  std::size_t slot_of(int x, int y) const;

  Geometry geometry_;
  Window window_;
  int ring_;  // N_max - 1
  // Every answered pixel keeps its own answer: a ring of the latest ring_ events within L of it,
  // newest at head_. An insert writes into the rings of the (up to (2L+1)^2) answered pixels
  // around it and a query only reads one ring, in order. Writing 25 entries costs less than
  // merging the rings of 25 pixels at query time, and shards split the writes between them.
  std::vector<int> column_;  // sensor column -> answered column, or -1
  int answered_width_ = 0;
  std::vector<Entry> rings_;
  std::vector<std::uint8_t> head_;
  std::int64_t last_t_;
  TimeBase time_;
  bool started_ = false;
};

}  // namespace evd
