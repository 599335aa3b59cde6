#include "stages/neighbourhood_index.hpp"

#include <algorithm>
#include <stdexcept>

namespace evd {

NeighbourhoodIndex::NeighbourhoodIndex(const Geometry& geometry, const Window& window)
    : geometry_(geometry), window_(window), ring_(window.N_max - 1) {
  if (!geometry.known()) throw std::invalid_argument("index needs a geometry");
  if (window.N_max < 1 || window.N_max > 64 || window.L < 1 || window.T_us < 1) throw std::invalid_argument("bad window");
  const std::size_t pixels = static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height);
  slots_.resize(pixels * static_cast<std::size_t>(std::max(ring_, 1)));
  count_.assign(pixels, 0);
  head_.assign(pixels, 0);
}

void NeighbourhoodIndex::insert(const Event& e, std::uint64_t seq) {
  if (ring_ == 0) return;
  const std::size_t pixel = static_cast<std::size_t>(e.y) * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(e.x);
  const std::size_t base = pixel * static_cast<std::size_t>(ring_);
  slots_[base + head_[pixel]] = {e.t, seq};
  head_[pixel] = static_cast<std::uint8_t>((head_[pixel] + 1) % ring_);
  if (count_[pixel] < ring_) ++count_[pixel];
}

void NeighbourhoodIndex::query(const Event& e, std::vector<Neighbour>& out) const {
  out.clear();
  if (ring_ == 0) return;
  const int L = window_.L;
  const std::int64_t oldest = e.t - window_.T_us;
  const int x0 = std::max(0, e.x - L), x1 = std::min(geometry_.width - 1, e.x + L);
  const int y0 = std::max(0, e.y - L), y1 = std::min(geometry_.height - 1, e.y + L);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const std::size_t pixel = static_cast<std::size_t>(y) * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(x);
      const std::size_t base = pixel * static_cast<std::size_t>(ring_);
      int slot = head_[pixel];
      for (int i = 0; i < count_[pixel]; ++i) {  // newest first
        slot = slot == 0 ? ring_ - 1 : slot - 1;
        const Slot& s = slots_[base + static_cast<std::size_t>(slot)];
        if (s.t < oldest) break;
        out.push_back({s.t, s.seq, static_cast<std::int16_t>(x - e.x), static_cast<std::int16_t>(y - e.y)});
      }
    }
  }
  const auto later = [](const Neighbour& a, const Neighbour& b) { return a.t != b.t ? a.t > b.t : a.seq > b.seq; };
  const std::size_t keep = std::min<std::size_t>(out.size(), static_cast<std::size_t>(ring_));
  std::partial_sort(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(keep), out.end(), later);
  out.resize(keep);
}

}  // namespace evd
