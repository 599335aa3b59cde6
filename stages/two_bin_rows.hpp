// Per-pixel counts over the current and the previous bin of a stream's time, kept in rows whose
// cells share one bin: a cell needs no bin of its own and a read no compare per cell. A row is
// turned over when the stream first needs it in a newer bin; what a read of it at that bin would
// have seen does not change. Used by the pixel activity and the hot-pixel memory, whose cells
// differ (a cell type gives `aged()`: itself as the next bin sees it, its current counts become
// the previous ones).
#pragma once

#include <span>

namespace evd {

// Brings `row`, whose counts are of bin `row_bin`, to `bin` (newer): one bin on, each cell aged;
// two or more, every count forgotten.
template <class Cell, class Bin>
void turn_over_row(std::span<Cell> row, Bin& row_bin, Bin bin) {
  const bool next = row_bin + 1 == bin;
  for (Cell& c : row) c = next ? c.aged() : Cell{};
  row_bin = bin;
}

}  // namespace evd
