#include "stages/pixel_activity.hpp"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <stdexcept>

#include "stages/cloned_per_isa.hpp"
#include "stages/two_bin_rows.hpp"

namespace evd {

namespace {
// Bins are counted from time 0; floor division keeps negative times in order too.
std::int64_t bin_of(std::int64_t t, std::int64_t bin_us) { return t >= 0 ? t / bin_us : -((-t + bin_us - 1) / bin_us); }
}  // namespace

PixelActivity::PixelActivity(const Geometry& geometry, std::int64_t bin_us, std::int64_t floor_us)
    : geometry_(geometry), bin_us_(bin_us), floor_us_(floor_us) {
  if (!geometry.known()) throw std::invalid_argument("pixel activity needs the sensor geometry");
  if (bin_us < 1) throw std::invalid_argument("pixel activity: the bin must be positive");
  if (floor_us < 0) throw std::invalid_argument("pixel activity: the floor of the covered time must not be negative");
  stride_ = static_cast<std::size_t>(geometry.width) + 2;
  // One spare cell: values() reads four cells of a row, the last one past the bottom-right corner.
  cells_.resize(stride_ * (static_cast<std::size_t>(geometry.height) + 2) + 1);
  row_bin_.assign(static_cast<std::size_t>(geometry.height) + 2, 0);  // 0: never (bins count from 2)
}

// Events come in time order, so nearly all fall in the bin of the one before: a compare instead
// of a 64-bit division per event, inline; the move to a new bin is out of line. An event earlier
// than the bin (out of order) counts in it.
__attribute__((always_inline)) inline std::uint32_t PixelActivity::bin_at(std::int64_t t) {
  if (started_ && t < bin_to_) return bin_;
  return enter_bin(t);
}

std::uint32_t PixelActivity::enter_bin(std::int64_t t) {
  const std::int64_t b = bin_of(t, bin_us_);
  if (!started_) {
    first_bin_ = b - 2;
    first_t_ = t;
    started_ = true;
  }
  bin_to_ = (b + 1) * bin_us_;
  bin_ = static_cast<std::uint32_t>(b - first_bin_);
  return bin_;
}

void PixelActivity::turn_over(std::size_t row, std::uint32_t bin) {
  turn_over_row(std::span<Cell>(cells_).subspan(row * stride_, stride_), row_bin_[row], bin);
}

__attribute__((always_inline)) inline float PixelActivity::scale_at(std::int64_t t, std::uint32_t bin) const {
  if (floor_us_ == 0) return 1.f;
  return scaled_at(t, bin);
}

float PixelActivity::scaled_at(std::int64_t t, std::uint32_t bin) const {
  const std::int64_t window_start = std::max(first_t_, (first_bin_ + static_cast<std::int64_t>(bin) - 1) * bin_us_);
  const std::int64_t covered = std::max(t - window_start, floor_us_);
  return static_cast<float>(2 * bin_us_) / static_cast<float>(covered);
}

// Inlined into both callers. The 3x3 block as three rows of four cells, in 4-lane vectors (SSE2,
// the baseline): a cell's count and the maximum over the eight neighbours without a branch or a
// compare chain per cell. The fourth cell of each row is read (the padding and one spare cell at
// the end make it exist) and masked out.
template <bool kRowsAtBin>
__attribute__((always_inline)) inline void PixelActivity::values(std::size_t at, std::size_t row_of_at, std::uint32_t bin, float scale, float& own, float& around) const {
  using U4 = std::uint32_t __attribute__((vector_size(16)));
  using I4 = std::int32_t __attribute__((vector_size(16)));
  static_assert(sizeof(Cell) == 4 && offsetof(Cell, current) == 0 && offsetof(Cell, previous) == 2);
  // A row's four cells, current | previous << 16 in each word; of each, what the window at `bin`
  // still holds: 0 bins behind the row's, both counts; 1, the current one; else (or a bin before
  // the row's) nothing.
  const auto row_counts = [&](std::size_t row, const Cell* first) {
    const std::uint32_t behind = kRowsAtBin ? 0 : bin - row_bin_[row];
    const U4 take_current = U4{} + (behind <= 1 ? 0xffffu : 0u), take_previous = U4{} + (behind == 0 ? 0xffffu : 0u);
    U4 packed;
    std::memcpy(&packed, first, 16);
    return (I4)((packed & take_current) + ((packed >> 16) & take_previous));
  };
  const I4 above = row_counts(row_of_at - 1, &cells_[at - stride_ - 1]), row = row_counts(row_of_at, &cells_[at - 1]),
           below = row_counts(row_of_at + 1, &cells_[at + stride_ - 1]);
  own = static_cast<float>(row[1]) * scale;
  // Counts are at most 2 x 65535, so signed maxima are exact; the centre and the fourth lanes are 0.
  const I4 keep_row = {-1, 0, -1, 0}, keep_three = {-1, -1, -1, 0};
  I4 m = row & keep_row;
  m = m > above ? m : above;
  m = m > below ? m : below;
  m &= keep_three;
  const I4 swapped = __builtin_shufflevector(m, m, 1, 0, 3, 2);
  m = m > swapped ? m : swapped;
  around = static_cast<float>(std::max(m[0], m[2])) * scale;
}

__attribute__((always_inline)) inline void PixelActivity::prefetch_cells(const Event& e) const {
  if (!geometry_.contains(e.x, e.y)) return;
  const Cell* row = &cells_[cell_of(e.x, e.y) - 1];
  __builtin_prefetch(row - stride_);
  __builtin_prefetch(row);
  __builtin_prefetch(row + stride_);
}

EVD_CLONED_PER_ISA void PixelActivity::measure(std::span<const Event> events, std::span<float> own, std::span<float> around) {
  if (own.size() < events.size() || around.size() < events.size()) throw std::invalid_argument("pixel activity: the outputs are shorter than the events");
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    // The cells of an event a few ahead asked for now: a random pixel's three rows miss the cache,
    // and one event's reads do not depend on the one before.
    if (i + kPrefetchAhead < events.size()) prefetch_cells(events[i + kPrefetchAhead]);
    if (!geometry_.contains(e.x, e.y)) {
      own[i] = around[i] = 0.f;
      continue;
    }
    const std::uint32_t bin = bin_at(e.t);
    const std::size_t at = cell_of(e.x, e.y), row = static_cast<std::size_t>(e.y) + 1;
    // The block's three rows brought to the event's bin first (rarely needed: a row turns over
    // once a bin), so that the read takes both counts of every cell.
    for (std::size_t r = row - 1; r <= row + 1; ++r)
      if (row_bin_[r] != bin) [[unlikely]] turn_over(r, bin);
    values<true>(at, row, bin, scale_at(e.t, bin), own[i], around[i]);
    Cell& c = cells_[at];
    if (c.current != 0xffff) ++c.current;
  }
}

void PixelActivity::prefetch(const Event& e) const { prefetch_cells(e); }

void PixelActivity::measure_probe(const Event& e, float& own, float& around) const {
  if (!started_ || !geometry_.contains(e.x, e.y)) {
    own = around = 0.f;
    return;
  }
  const auto bin = e.t < bin_to_ ? bin_ : static_cast<std::uint32_t>(bin_of(e.t, bin_us_) - first_bin_);
  values<false>(cell_of(e.x, e.y), static_cast<std::size_t>(e.y) + 1, bin, scale_at(e.t, bin), own, around);
}

}  // namespace evd
