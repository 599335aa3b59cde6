#include "stages/filters/liu.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace evd {

LiuFilter::LiuFilter(const Geometry& geometry, int shift, std::int64_t dt_us)
    : geometry_(geometry), shift_(shift), dt_us_(dt_us) {
  if (shift < 0 || shift > 6) throw std::invalid_argument("liu: S must be 0..6");
  if (dt_us < 1) throw std::invalid_argument("liu: dt must be at least 1 us");
  groups_x_ = (geometry.width + (1 << shift) - 1) >> shift;
  groups_y_ = (geometry.height + (1 << shift) - 1) >> shift;
  last_t_.assign(static_cast<std::size_t>(groups_x_) * static_cast<std::size_t>(groups_y_), std::numeric_limits<std::int64_t>::min() / 2);
}

void LiuFilter::decide(std::span<const Event> events, std::span<Decision> out) {
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!geometry_.contains(e.x, e.y)) {
      out[i] = Decision{0.f, 0, 0};
      continue;
    }
    const int gx = e.x >> shift_, gy = e.y >> shift_;
    int support = 0;
    for (int y = std::max(0, gy - 1); y <= std::min(groups_y_ - 1, gy + 1); ++y)
      for (int x = std::max(0, gx - 1); x <= std::min(groups_x_ - 1, gx + 1); ++x)
        support += e.t - last_t_[static_cast<std::size_t>(y) * static_cast<std::size_t>(groups_x_) + static_cast<std::size_t>(x)] < dt_us_;
    out[i] = Decision{static_cast<float>(support) / 9.f, static_cast<std::uint8_t>(support > 0), 1};
    last_t_[static_cast<std::size_t>(gy) * static_cast<std::size_t>(groups_x_) + static_cast<std::size_t>(gx)] = e.t;
  }
}

std::string LiuFilter::describe() const { return "liu:s=" + std::to_string(shift_) + ",dt=" + std::to_string(dt_us_); }

}  // namespace evd
