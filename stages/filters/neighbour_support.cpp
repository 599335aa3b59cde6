#include "stages/filters/neighbour_support.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace evd {

namespace {
constexpr std::int32_t kNever = TimeBase::kNever;
constexpr std::int64_t kRange = TimeBase::kRange;
}

NeighbourSupportFilter::NeighbourSupportFilter(const Geometry& geometry, const NeighbourSupportParams& params)
    : geometry_(geometry), params_(params) {
  if (params.radius < 1 || params.radius > 7) throw std::invalid_argument(params.name + ": radius must be 1..7");
  // Below 2^30 us a "never" cell (offset -2^30) can never be within dt of an offset >= 0.
  if (params.dt_us < 1 || params.dt_us >= kRange)
    throw std::invalid_argument(params.name + ": dt must be 1 us .. " + std::to_string(kRange - 1) + " us");
  const int square = (2 * params.radius + 1) * (2 * params.radius + 1) - 1;
  if (params.min_support < 1 || params.min_support > square)
    throw std::invalid_argument(params.name + ": k must be 1.." + std::to_string(square));
  const int r = params.radius;
  stride_ = static_cast<std::size_t>(geometry.width + 2 * r);
  const std::size_t cells = stride_ * static_cast<std::size_t>(geometry.height + 2 * r);
  (params.same_polarity ? by_polarity_[0] : any_).assign(cells, kNever);
  if (params.same_polarity) by_polarity_[1].assign(cells, kNever);
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      if (dx != 0 || dy != 0) offsets_.push_back(static_cast<std::ptrdiff_t>(dy) * static_cast<std::ptrdiff_t>(stride_) + dx);
}

inline std::size_t NeighbourSupportFilter::slot(const Event& e) const {
  const auto r = static_cast<std::size_t>(params_.radius);
  return (static_cast<std::size_t>(e.y) + r) * stride_ + static_cast<std::size_t>(e.x) + r;
}

inline std::int32_t NeighbourSupportFilter::offset_of(std::int64_t t) {
  return time_.offset_of(t, [this](std::int64_t delta) {
    for (std::vector<std::int32_t>* grid : {&any_, &by_polarity_[0], &by_polarity_[1]})
      for (std::int32_t& cell : *grid) cell = TimeBase::shifted(cell, delta);
  });
}

template <bool kSamePolarity, bool k3x3>
void NeighbourSupportFilter::run(std::span<const Event> events, std::span<Decision> out) {
  const float per_supporter = 1.f / static_cast<float>(offsets_.size());  // a division per event costs a tenth of the filter
  const auto dt = static_cast<std::int32_t>(params_.dt_us);
  const auto s = static_cast<std::ptrdiff_t>(stride_);
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!geometry_.contains(e.x, e.y)) [[unlikely]] {
      out[i] = Decision{0.f, 0, 0};
      continue;
    }
    const std::int32_t now = offset_of(e.t);
    std::int32_t* const at = (kSamePolarity ? by_polarity_[e.p & 1] : any_).data() + slot(e);
    int support = 0;
    if constexpr (k3x3) {  // the common case: three rows of fixed loads, no loop
      const std::int32_t* up = at - s;
      const std::int32_t* down = at + s;
      support = (now - up[-1] < dt) + (now - up[0] < dt) + (now - up[1] < dt) + (now - at[-1] < dt) +
                (now - at[1] < dt) + (now - down[-1] < dt) + (now - down[0] < dt) + (now - down[1] < dt);
    } else {
      for (const std::ptrdiff_t off : offsets_) support += now - at[off] < dt;
    }
    out[i] = Decision{static_cast<float>(support) * per_supporter, static_cast<std::uint8_t>(support >= params_.min_support), 1};
    *at = now;
  }
}

void NeighbourSupportFilter::decide(std::span<const Event> events, std::span<Decision> out) {
  const bool small = params_.radius == 1;
  if (params_.same_polarity)
    small ? run<true, true>(events, out) : run<true, false>(events, out);
  else
    small ? run<false, true>(events, out) : run<false, false>(events, out);
}

std::string NeighbourSupportFilter::describe() const {
  return params_.name + ":radius=" + std::to_string(params_.radius) + ",dt=" + std::to_string(params_.dt_us) +
         ",k=" + std::to_string(params_.min_support) + ",polarity=" + (params_.same_polarity ? "1" : "0");
}

}  // namespace evd
