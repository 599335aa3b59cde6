#include "stages/filters/yang.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace evd {

YangFilter::YangFilter(const Geometry& geometry, int radius, std::int64_t dt_us, int density, int history)
    : geometry_(geometry), radius_(radius), density_(density), history_(history), dt_us_(dt_us) {
  if (radius < 1 || radius > 7) throw std::invalid_argument("yang: radius must be 1..7");
  if (dt_us < 1) throw std::invalid_argument("yang: dt must be at least 1 us");
  if (density < 1) throw std::invalid_argument("yang: density must be at least 1");
  if (history < 1 || history > 64) throw std::invalid_argument("yang: history must be 1..64");
  const std::size_t pixels = static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height);
  times_.assign(pixels * static_cast<std::size_t>(history), std::numeric_limits<std::int64_t>::min() / 2);
  head_.assign(pixels, 0);
  latest_.assign(pixels, std::numeric_limits<std::int64_t>::min() / 2);
}

void YangFilter::decide(std::span<const Event> events, std::span<Decision> out) {
  const auto w = static_cast<std::size_t>(geometry_.width);
  const auto k = static_cast<std::size_t>(history_);
  const int window = (2 * radius_ + 1) * (2 * radius_ + 1) * history_;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!geometry_.contains(e.x, e.y)) {
      out[i] = Decision{0.f, 0, 0};
      continue;
    }
    int own = 0, others = 0;
    for (int y = std::max(0, e.y - radius_); y <= std::min(geometry_.height - 1, e.y + radius_); ++y)
      for (int x = std::max(0, e.x - radius_); x <= std::min(geometry_.width - 1, e.x + radius_); ++x) {
        const std::size_t q = static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x);
        if (e.t - latest_[q] >= dt_us_) continue;
        const std::int64_t* ts = &times_[q * k];
        int n = 0;
        for (std::size_t j = 0; j < k; ++j) n += e.t - ts[j] < dt_us_;
        (x == e.x && y == e.y ? own : others) += n;
      }
    const int support = own + others;
    out[i] = Decision{static_cast<float>(support) / static_cast<float>(window), static_cast<std::uint8_t>(support >= density_ && others > 0), 1};
    const std::size_t p = static_cast<std::size_t>(e.y) * w + static_cast<std::size_t>(e.x);
    times_[p * k + head_[p]] = e.t;
    latest_[p] = std::max(latest_[p], e.t);
    head_[p] = static_cast<std::uint8_t>((head_[p] + 1) % history_);
  }
}

std::string YangFilter::describe() const {
  return "yang:radius=" + std::to_string(radius_) + ",dt=" + std::to_string(dt_us_) + ",density=" + std::to_string(density_) +
         ",history=" + std::to_string(history_);
}

}  // namespace evd
