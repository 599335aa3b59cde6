// How busy an event's own pixel has been against its neighbours, over a long window: the mark of
// a hot pixel, which fires far more often than the pixels around it for as long as it is watched,
// where an edge passing fires a pixel and its neighbours alike. Per event: `own`, the events its
// pixel had in the current and the previous bin of `bin_us` before it, and `around`, the largest
// of that count among its 8 neighbours (those inside the sensor): along an edge at least one
// neighbour fires as often as the pixel does, while nothing around a hot pixel keeps up with it.
// Counted over the whole sensor in stream order, like the noise rate and the support counts.
//
// With a `floor_us` > 0 both are scaled to what the window would hold over its full length (two
// bins) at the pace it saw: the count times 2 `bin_us` / the time the window has covered since the
// stream began, that time taken as at least `floor_us`. A window is then the same measure in the
// first milliseconds of a stream as later (a hot pixel at 500 Hz already stands out after a few
// of its events) and whether the current bin has just begun or nearly ended. With 0, the raw
// counts (what the models trained before it read).
//
// Promises: an event's values depend on the events before it in stream order and on nothing after
// it; a probe (measure_probe) reads without counting. Events outside the geometry get 0 and
// change nothing. Events come in time order (an event earlier than the bin of the one before it
// counts in that bin).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <evdenoise/event.hpp>

namespace evd {

class PixelActivity {
 public:
  static constexpr std::int64_t kDefaultBinUs = std::int64_t{1} << 17;  // 131 ms: a window of 131-262 ms

  // Throws std::invalid_argument for an unknown geometry, a bin that is not positive or a negative floor.
  explicit PixelActivity(const Geometry& geometry, std::int64_t bin_us = kDefaultBinUs, std::int64_t floor_us = 0);
  // own[i] and around[i] for each event of `events` (the stream's next events, in time order).
  void measure(std::span<const Event> events, std::span<float> own, std::span<float> around);
  // The values an event `e` would get now, without counting it.
  void measure_probe(const Event& e, float& own, float& around) const;
  // Asks the cache for the cells that measuring `e` reads (no effect on any value): a probe's
  // pixel is random, so its reads miss unless asked for some events before it.
  void prefetch(const Event& e) const;

 private:
  // 4 bytes a pixel: a 3x3 block is three 16-byte reads. A row's cells share one bin
  // (stages/two_bin_rows.hpp) and turn over when an event's block first reaches the row in a new
  // bin (1.4 KB for a row of a DAVIS346): no event waits for a pass over the whole sensor. Counts
  // saturate at 65535.
  static constexpr std::size_t kPrefetchAhead = 8;
  struct Cell {
    std::uint16_t current = 0, previous = 0;  // the events of the row's bin, and of the one before
    Cell aged() const { return {0, current}; }
  };
  void prefetch_cells(const Event& e) const;
  // The counts around cell `at` (in padded row `row`) as the window of bin `bin` holds them;
  // kRowsAtBin: the block's rows are known to be of that bin.
  template <bool kRowsAtBin>
  void values(std::size_t at, std::size_t row, std::uint32_t bin, float scale, float& own, float& around) const;
  void turn_over(std::size_t row, std::uint32_t bin);
  float scale_at(std::int64_t t, std::uint32_t bin) const;  // at time t, in relative bin `bin`; 1 for raw counts
  float scaled_at(std::int64_t t, std::uint32_t bin) const;  // the same with a floor
  std::uint32_t bin_at(std::int64_t t);  // relative to the first event's bin, which it sets
  std::uint32_t enter_bin(std::int64_t t);  // bin_at for the first event, or a time past the last event's bin
  std::size_t cell_of(int x, int y) const { return static_cast<std::size_t>(y + 1) * stride_ + static_cast<std::size_t>(x + 1); }

  Geometry geometry_;
  std::int64_t bin_us_, floor_us_;
  std::int64_t first_bin_ = 0, first_t_ = 0;
  std::int64_t bin_to_ = 0;  // where the last event's bin ends
  std::uint32_t bin_ = 0;                   // and its number, relative to first_bin_
  bool started_ = false;
  std::size_t stride_;
  std::vector<Cell> cells_;  // padded by one pixel of never-firing cells on every side, and one spare cell
  std::vector<std::uint32_t> row_bin_;  // per padded row, the bin its `current` counts are of
};

}  // namespace evd
