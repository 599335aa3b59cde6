#include "stages/pixel_activity.hpp"

#include <algorithm>
#include <stdexcept>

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
  cells_.resize(stride_ * (static_cast<std::size_t>(geometry.height) + 2));
}

inline std::uint32_t PixelActivity::count_at(const Cell& c, std::uint32_t bin) {
  const std::uint32_t behind = bin - c.bin;  // 0: this bin, 1: the one before, else older (or never)
  // Masks rather than branches: which of the two a neighbour contributes is unpredictable.
  const std::uint32_t previous_mask = 0u - static_cast<std::uint32_t>(behind == 0), current_mask = 0u - static_cast<std::uint32_t>(behind <= 1);
  return (std::uint32_t{c.previous} & previous_mask) + (std::uint32_t{c.current} & current_mask);
}

std::uint32_t PixelActivity::bin_at(std::int64_t t) {
  // Events come in time order, so nearly all fall in the bin of the one before: a compare
  // instead of a 64-bit division per event.
  if (started_ && t >= bin_from_ && t < bin_to_) return bin_;
  const std::int64_t b = bin_of(t, bin_us_);
  if (!started_) {
    first_bin_ = b - 2;
    first_t_ = t;
    started_ = true;
  }
  bin_from_ = b * bin_us_;
  bin_to_ = bin_from_ + bin_us_;
  bin_ = static_cast<std::uint32_t>(b - first_bin_);
  return bin_;
}

float PixelActivity::scale_at(std::int64_t t, std::uint32_t bin) const {
  if (floor_us_ == 0) return 1.f;
  const std::int64_t window_start = std::max(first_t_, (first_bin_ + static_cast<std::int64_t>(bin) - 1) * bin_us_);
  const std::int64_t covered = std::max(t - window_start, floor_us_);
  return static_cast<float>(2 * bin_us_) / static_cast<float>(covered);
}

// Inlined into both callers: it is a few compares, and a call keeps the counts out of registers.
__attribute__((always_inline)) inline void PixelActivity::values(std::size_t at, std::uint32_t bin, float scale, float& own, float& around) const {
  const Cell* above = &cells_[at - stride_ - 1];
  const Cell* row = &cells_[at - 1];
  const Cell* below = &cells_[at + stride_ - 1];
  own = static_cast<float>(count_at(row[1], bin)) * scale;
  // The eight neighbours as a tree of maxima (an initializer list of them goes through memory).
  const std::uint32_t a = std::max(count_at(above[0], bin), count_at(above[1], bin)), b = std::max(count_at(above[2], bin), count_at(row[0], bin));
  const std::uint32_t c = std::max(count_at(row[2], bin), count_at(below[0], bin)), d = std::max(count_at(below[1], bin), count_at(below[2], bin));
  around = static_cast<float>(std::max(std::max(a, b), std::max(c, d))) * scale;
}

__attribute__((always_inline)) inline void PixelActivity::prefetch_cells(const Event& e) const {
  if (!geometry_.contains(e.x, e.y)) return;
  const Cell* row = &cells_[cell_of(e.x, e.y) - 1];
  __builtin_prefetch(row - stride_);
  __builtin_prefetch(row);
  __builtin_prefetch(row + stride_);
}

void PixelActivity::measure(std::span<const Event> events, std::span<float> own, std::span<float> around) {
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
    const std::size_t at = cell_of(e.x, e.y);
    values(at, bin, scale_at(e.t, bin), own[i], around[i]);
    Cell& c = cells_[at];
    if (c.bin != bin) {
      c.previous = c.bin == bin - 1 ? c.current : 0;
      c.current = 0;
      c.bin = bin;
    }
    if (c.current != 0xffff) ++c.current;
  }
}

void PixelActivity::prefetch(const Event& e) const { prefetch_cells(e); }

void PixelActivity::measure_probe(const Event& e, float& own, float& around) const {
  if (!started_ || !geometry_.contains(e.x, e.y)) {
    own = around = 0.f;
    return;
  }
  const auto bin = e.t >= bin_from_ && e.t < bin_to_ ? bin_ : static_cast<std::uint32_t>(bin_of(e.t, bin_us_) - first_bin_);
  values(cell_of(e.x, e.y), bin, scale_at(e.t, bin), own, around);
}

}  // namespace evd
