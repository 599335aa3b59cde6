#include "stages/pixel_activity.hpp"

#include <algorithm>
#include <stdexcept>

namespace evd {

namespace {
// Bins are counted from time 0; floor division keeps negative times in order too.
std::int64_t bin_of(std::int64_t t, std::int64_t bin_us) { return t >= 0 ? t / bin_us : -((-t + bin_us - 1) / bin_us); }
}  // namespace

PixelActivity::PixelActivity(const Geometry& geometry, std::int64_t bin_us) : geometry_(geometry), bin_us_(bin_us) {
  if (!geometry.known()) throw std::invalid_argument("pixel activity needs the sensor geometry");
  if (bin_us < 1) throw std::invalid_argument("pixel activity: the bin must be positive");
  cells_.resize(static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height));
}

std::uint32_t PixelActivity::count_at(const Cell& c, std::int64_t bin) const {
  if (c.bin == bin) return c.current + c.previous;
  if (c.bin == bin - 1) return c.current;
  return 0;
}

void PixelActivity::values(int x, int y, std::int64_t bin, float& own, float& around) const {
  const auto width = static_cast<std::size_t>(geometry_.width);
  own = static_cast<float>(count_at(cells_[static_cast<std::size_t>(y) * width + static_cast<std::size_t>(x)], bin));
  std::uint32_t busiest = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if ((dx != 0 || dy != 0) && geometry_.contains(x + dx, y + dy))
        busiest = std::max(busiest, count_at(cells_[static_cast<std::size_t>(y + dy) * width + static_cast<std::size_t>(x + dx)], bin));
  around = static_cast<float>(busiest);
}

void PixelActivity::measure(std::span<const Event> events, std::span<float> own, std::span<float> around) {
  if (own.size() < events.size() || around.size() < events.size()) throw std::invalid_argument("pixel activity: the outputs are shorter than the events");
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!geometry_.contains(e.x, e.y)) {
      own[i] = around[i] = 0.f;
      continue;
    }
    const std::int64_t bin = bin_of(e.t, bin_us_);
    values(e.x, e.y, bin, own[i], around[i]);
    Cell& c = cells_[static_cast<std::size_t>(e.y) * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(e.x)];
    if (c.bin != bin) {
      c.previous = c.bin == bin - 1 ? c.current : 0;
      c.current = 0;
      c.bin = bin;
    }
    ++c.current;
  }
}

void PixelActivity::measure_probe(const Event& e, float& own, float& around) const {
  if (!geometry_.contains(e.x, e.y)) {
    own = around = 0.f;
    return;
  }
  values(e.x, e.y, bin_of(e.t, bin_us_), own, around);
}

}  // namespace evd
