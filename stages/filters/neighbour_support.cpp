#include "stages/filters/neighbour_support.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace evd {

namespace {
constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::min() / 2;  // t - kNever never underflows
}

NeighbourSupportFilter::NeighbourSupportFilter(const Geometry& geometry, const NeighbourSupportParams& params)
    : geometry_(geometry), params_(params),
      last_t_(static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height), kNever),
      last_p_(last_t_.size(), 0) {
  if (params.radius < 1 || params.radius > 7) throw std::invalid_argument(params.name + ": radius must be 1..7");
  if (params.dt_us < 1) throw std::invalid_argument(params.name + ": dt must be at least 1 us");
  const int square = (2 * params.radius + 1) * (2 * params.radius + 1) - 1;
  if (params.min_support < 1 || params.min_support > square)
    throw std::invalid_argument(params.name + ": k must be 1.." + std::to_string(square));
}

void NeighbourSupportFilter::decide(std::span<const Event> events, std::span<Decision> out) {
  const int r = params_.radius;
  const auto w = static_cast<std::size_t>(geometry_.width);
  const int square = (2 * r + 1) * (2 * r + 1) - 1;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    Decision& d = out[i];
    if (!geometry_.contains(e.x, e.y)) {
      d = Decision{0.f, 0, 0};
      continue;
    }
    int support = 0;
    for (int y = std::max(0, e.y - r); y <= std::min(geometry_.height - 1, e.y + r); ++y)
      for (int x = std::max(0, e.x - r); x <= std::min(geometry_.width - 1, e.x + r); ++x) {
        const std::size_t p = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
        const bool own = x == e.x && y == e.y;
        support += !own && e.t - last_t_[p] < params_.dt_us && (!params_.same_polarity || last_p_[p] == e.p);
      }
    d.valid = 1;
    d.keep = support >= params_.min_support;
    d.score = static_cast<float>(support) / static_cast<float>(square);
    const std::size_t own = static_cast<std::size_t>(e.y) * w + static_cast<std::size_t>(e.x);
    last_t_[own] = e.t;
    last_p_[own] = e.p;
  }
}

std::string NeighbourSupportFilter::describe() const {
  return params_.name + ":radius=" + std::to_string(params_.radius) + ",dt=" + std::to_string(params_.dt_us) +
         ",k=" + std::to_string(params_.min_support) + ",polarity=" + (params_.same_polarity ? "1" : "0");
}

}  // namespace evd
