#include "stages/filters/refractory.hpp"

#include <limits>
#include <stdexcept>

namespace evd {

RefractoryFilter::RefractoryFilter(const Geometry& geometry, std::int64_t period_us)
    : geometry_(geometry), period_us_(period_us),
      last_t_(static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height), std::numeric_limits<std::int64_t>::min() / 2) {
  if (period_us < 1) throw std::invalid_argument("refractory: the period must be at least 1 us");
}

void RefractoryFilter::decide(std::span<const Event> events, std::span<Decision> out) {
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!geometry_.contains(e.x, e.y)) {
      out[i] = Decision{0.f, 0, 0};
      continue;
    }
    std::int64_t& last = last_t_[static_cast<std::size_t>(e.y) * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(e.x)];
    const bool keep = e.t - last >= period_us_;
    out[i] = Decision{keep ? 1.f : 0.f, static_cast<std::uint8_t>(keep), 1};
    last = e.t;
  }
}

std::string RefractoryFilter::describe() const { return "refractory:period=" + std::to_string(period_us_); }

}  // namespace evd
