#include "stages/filters/neighbour_support.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace evd {

namespace {
constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::min() / 2;  // t - kNever never underflows
}

NeighbourSupportFilter::NeighbourSupportFilter(const Geometry& geometry, const NeighbourSupportParams& params)
    : geometry_(geometry), params_(params) {
  if (params.radius < 1 || params.radius > 7) throw std::invalid_argument(params.name + ": radius must be 1..7");
  if (params.dt_us < 1) throw std::invalid_argument(params.name + ": dt must be at least 1 us");
  const int square = (2 * params.radius + 1) * (2 * params.radius + 1) - 1;
  if (params.min_support < 1 || params.min_support > square)
    throw std::invalid_argument(params.name + ": k must be 1.." + std::to_string(square));
  const int r = params.radius;
  stride_ = static_cast<std::size_t>(geometry.width + 2 * r);
  const std::size_t cells = stride_ * static_cast<std::size_t>(geometry.height + 2 * r);
  any_.assign(cells, kNever);
  by_polarity_[0].assign(cells, kNever);
  by_polarity_[1].assign(cells, kNever);
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (dx != 0 || dy != 0) offsets_.push_back(static_cast<std::ptrdiff_t>(dy) * static_cast<std::ptrdiff_t>(stride_) + dx);
}

std::size_t NeighbourSupportFilter::slot(const Event& e) const {
  const auto r = static_cast<std::size_t>(params_.radius);
  return (static_cast<std::size_t>(e.y) + r) * stride_ + static_cast<std::size_t>(e.x) + r;
}

void NeighbourSupportFilter::decide(std::span<const Event> events, std::span<Decision> out) {
  const auto square = static_cast<float>(offsets_.size());
  const std::int64_t dt = params_.dt_us;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!geometry_.contains(e.x, e.y)) {
      out[i] = Decision{0.f, 0, 0};
      continue;
    }
    const std::size_t at = slot(e);
    std::vector<std::int64_t>& grid = params_.same_polarity ? by_polarity_[e.p & 1] : any_;
    const std::int64_t* last = grid.data() + at;
    int support = 0;
    if (offsets_.size() == 8) {  // 3x3, the common case: a fixed, unrolled set of loads
      const std::ptrdiff_t s = static_cast<std::ptrdiff_t>(stride_);
      const std::ptrdiff_t near[8] = {-s - 1, -s, -s + 1, -1, 1, s - 1, s, s + 1};
      for (const std::ptrdiff_t off : near) support += e.t - last[off] < dt;
    } else {
      for (const std::ptrdiff_t off : offsets_) support += e.t - last[off] < dt;
    }
    out[i] = Decision{static_cast<float>(support) / square, static_cast<std::uint8_t>(support >= params_.min_support), 1};
    grid[at] = e.t;
  }
}

std::string NeighbourSupportFilter::describe() const {
  return params_.name + ":radius=" + std::to_string(params_.radius) + ",dt=" + std::to_string(params_.dt_us) +
         ",k=" + std::to_string(params_.min_support) + ",polarity=" + (params_.same_polarity ? "1" : "0");
}

}  // namespace evd
