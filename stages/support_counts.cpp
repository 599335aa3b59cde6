#include "stages/support_counts.hpp"
#include "stages/cloned_per_isa.hpp"

#include <algorithm>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace evd {

namespace {

// One lane per window (GCC and Clang vector extensions).
using Lanes = std::int32_t __attribute__((vector_size(4 * SupportCountParams::kMaxWindows)));

// The square of radius R around `centre`, known at compile time so that it unrolls into loads at
// fixed offsets from each row. A neighbour fired within window d when its time is after
// now - window_d (`after`, one lane per window; no age is computed): a broadcast compare and a
// subtract per neighbour, into two sums so that they do not wait on each other.
template <int R>
__attribute__((always_inline)) inline void square_support(const std::int32_t* centre, std::ptrdiff_t stride, const Lanes& after, Lanes& within) {
  Lanes odd{}, even{};
#pragma GCC unroll 15
  for (int dy = -R; dy <= R; ++dy) {
    const std::int32_t* row = centre + dy * stride;
#pragma GCC unroll 15
    for (int dx = -R; dx <= R; ++dx) {
      if (dx == 0 && dy == 0) continue;
      if ((dx + R) % 2) odd -= (Lanes{} + row[dx]) > after;  // true is -1 in a vector comparison
      else even -= (Lanes{} + row[dx]) > after;
    }
  }
  within = odd + even;
}


// Each window's count around the grid cell `centre` at time `now` (relative to the base), the
// first `windows` of them into `out`. Every window's count at once, one lane each (the unused
// windows are 0: no time is after now). Lanes across the windows, not across neighbours:
// auto-vectorisation over the neighbours gathered them and was four times slower. The 16 lanes
// are one AVX-512 vector, two AVX2 ones or four SSE ones: cloned per instruction set, the widest
// the CPU has runs (a portable build counted at a third of the speed of a native one). Nothing
// vector-typed crosses the call, whose ABI would differ between the clones.
EVD_CLONED_PER_ISA void support_at(const std::int32_t* centre, std::ptrdiff_t stride, int radius, const std::int32_t* windows, std::int32_t now,
                                   std::uint8_t* out, std::size_t count) {
  Lanes window_lanes;
  std::memcpy(&window_lanes, windows, sizeof(Lanes));
  const Lanes after = (Lanes{} + now) - window_lanes;
  Lanes within;
  switch (radius) {
    case 1: square_support<1>(centre, stride, after, within); break;
    case 2: square_support<2>(centre, stride, after, within); break;
    case 3: square_support<3>(centre, stride, after, within); break;
    case 4: square_support<4>(centre, stride, after, within); break;
    case 5: square_support<5>(centre, stride, after, within); break;
    case 6: square_support<6>(centre, stride, after, within); break;
    default: square_support<7>(centre, stride, after, within); break;
  }
  for (std::size_t d = 0; d < count; ++d) out[d] = static_cast<std::uint8_t>(within[d]);
}

}  // namespace

SupportCounter::SupportCounter(const Geometry& geometry, const SupportCountParams& params)
    : geometry_(geometry), radius_(params.radius), window_count_(params.windows_us.size()) {
  if (window_count_ == 0 || window_count_ > SupportCountParams::kMaxWindows) throw std::invalid_argument("support counts need 1 to 16 windows");
  if (radius_ < 1 || radius_ > 7) throw std::invalid_argument("support counts: the radius must be 1..7");
  for (std::size_t d = 0; d < window_count_; ++d) {
    if (params.windows_us[d] < 1 || (d > 0 && params.windows_us[d] <= params.windows_us[d - 1]))
      throw std::invalid_argument("support counts: the windows must be positive and ascending");
    windows_[d] = static_cast<std::int32_t>(std::min(params.windows_us[d], TimeBase::kRange));
  }
  stride_ = static_cast<std::size_t>(geometry.width + 2 * radius_);
  const std::size_t rows = static_cast<std::size_t>(geometry.height + 2 * radius_);
  for (auto& grid : last_) grid.assign(stride_ * rows, TimeBase::kNever);
}

void SupportCounter::count(std::span<const Event> events, std::span<std::uint8_t> counts) {
  const std::size_t D = window_count_;
  if (counts.size() < events.size() * D) throw std::invalid_argument("support counts: the output is shorter than the events times the windows");
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    std::uint8_t* out = counts.data() + i * D;
    std::fill(out, out + D, std::uint8_t{0});
    if (e.x < 0 || e.y < 0 || e.x >= geometry_.width || e.y >= geometry_.height) continue;
    started_ = true;
    const std::int32_t now = time_.offset_of(e.t, [this](std::int64_t delta) {
      for (auto& grid : last_)
        for (auto& v : grid) v = TimeBase::shifted(v, delta);
    });
    auto& grid = last_[e.p & 1];
    const std::size_t at = static_cast<std::size_t>(e.y + radius_) * stride_ + static_cast<std::size_t>(e.x + radius_);
    support_at(grid.data() + at, static_cast<std::ptrdiff_t>(stride_), radius_, windows_.data(), now, out, D);
    grid[at] = now;
  }
}


void SupportCounter::prefetch(const Event& e) const {
  if (!geometry_.contains(e.x, e.y)) return;
  const std::int32_t* centre = last_[e.p & 1].data() + static_cast<std::size_t>(e.y + radius_) * stride_ + static_cast<std::size_t>(e.x + radius_);
  // Each row of the square spans at most two cache lines: its first and last pixels name both.
  for (int dy = -radius_; dy <= radius_; ++dy) {
    const std::int32_t* row = centre + dy * static_cast<std::ptrdiff_t>(stride_);
    __builtin_prefetch(row - radius_);
    __builtin_prefetch(row + radius_);
  }
}

void SupportCounter::count_probe(const Event& e, std::span<std::uint8_t> out) const {
  const std::size_t D = window_count_;
  if (out.size() < D) throw std::invalid_argument("support counts: the output is shorter than the windows");
  std::fill(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(D), std::uint8_t{0});
  // Before the first event nothing has fired; a probe never moves the base, so a time past the
  // range is read as its end (every window is shorter than it).
  if (!started_ || !geometry_.contains(e.x, e.y)) return;
  const std::int32_t now = time_.peek(e.t);
  const std::size_t at = static_cast<std::size_t>(e.y + radius_) * stride_ + static_cast<std::size_t>(e.x + radius_);
  support_at(last_[e.p & 1].data() + at, static_cast<std::ptrdiff_t>(stride_), radius_, windows_.data(), now, out.data(), D);
}

}  // namespace evd
