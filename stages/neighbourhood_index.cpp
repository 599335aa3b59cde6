#include "stages/neighbourhood_index.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace evd {

NeighbourhoodIndex::NeighbourhoodIndex(const Geometry& geometry, const Window& window)
    : geometry_(geometry), window_(window), ring_(window.N_max - 1) {
  if (!geometry.known()) throw std::invalid_argument("index needs a geometry");
  if (window.N_max < 1 || window.N_max > 64 || window.L < 1 || window.L > 7 || window.T_us < 1) throw std::invalid_argument("bad window");
  const std::size_t pixels = static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height);
  t_.assign(pixels * static_cast<std::size_t>(std::max(ring_, 1)), std::numeric_limits<std::int64_t>::min());
  seq_.assign(t_.size(), 0);
  newest_.assign(pixels, std::numeric_limits<std::int64_t>::min());
}

void NeighbourhoodIndex::insert(const Event& e, std::uint64_t seq) {
  if (ring_ == 0) return;
  const std::size_t pixel = static_cast<std::size_t>(e.y) * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(e.x);
  const std::size_t base = pixel * static_cast<std::size_t>(ring_);
  // Newest first: shift the pixel's entries down by one (the oldest falls off) and write in front.
  const auto keep = static_cast<std::size_t>(ring_ - 1);
  std::copy_backward(t_.begin() + static_cast<long>(base), t_.begin() + static_cast<long>(base + keep), t_.begin() + static_cast<long>(base + keep + 1));
  std::copy_backward(seq_.begin() + static_cast<long>(base), seq_.begin() + static_cast<long>(base + keep), seq_.begin() + static_cast<long>(base + keep + 1));
  t_[base] = e.t;
  seq_[base] = seq;
  newest_[pixel] = e.t;
}

void NeighbourhoodIndex::query(const Event& e, std::vector<Neighbour>& out) const {
  out.clear();
  if (ring_ == 0) return;
  const int L = window_.L;
  const std::int64_t oldest = e.t - window_.T_us;
  const int x0 = std::max(0, e.x - L), x1 = std::min(geometry_.width - 1, e.x + L);
  const int y0 = std::max(0, e.y - L), y1 = std::min(geometry_.height - 1, e.y + L);
  // Each pixel's entries are newest first, so the latest N_max - 1 of the volume are a merge of
  // the pixels' heads: take the latest head (a max over a small dense array, which vectorises),
  // advance that pixel, repeat. Stream positions are read only when heads tie in time.
  // (A binary heap of the heads measured slower here: its branches mispredict.)
  constexpr std::size_t kMaxPixels = 15 * 15;
  alignas(64) std::int64_t head[kMaxPixels];
  std::size_t slot[kMaxPixels], end[kMaxPixels];
  std::int16_t dx[kMaxPixels], dy[kMaxPixels];
  std::size_t live = 0;
  for (int y = y0; y <= y1; ++y) {
    const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(geometry_.width);
    for (int x = x0; x <= x1; ++x) {
      const std::size_t pixel = row + static_cast<std::size_t>(x);
      if (newest_[pixel] < oldest) continue;
      const std::size_t base = pixel * static_cast<std::size_t>(ring_);
      head[live] = t_[base];
      slot[live] = base;
      end[live] = base + static_cast<std::size_t>(ring_);
      dx[live] = static_cast<std::int16_t>(x - e.x);
      dy[live] = static_cast<std::int16_t>(y - e.y);
      ++live;
    }
  }
  constexpr std::int64_t kDone = std::numeric_limits<std::int64_t>::min();
  for (int n = 0; n < ring_ && live > 0; ++n) {
    std::int64_t latest = kDone;
    for (std::size_t c = 0; c < live; ++c) latest = std::max(latest, head[c]);
    if (latest < oldest) break;
    std::size_t best = live;
    for (std::size_t c = 0; c < live; ++c) {
      if (head[c] != latest) continue;
      if (best == live || seq_[slot[c]] > seq_[slot[best]]) best = c;
    }
    out.push_back({latest, seq_[slot[best]], dx[best], dy[best]});
    head[best] = ++slot[best] < end[best] ? t_[slot[best]] : kDone;
  }
}

}  // namespace evd
