#include "stages/filters/khodamoradi.hpp"

#include <algorithm>
#include <cstdlib>
#include <limits>
#include <stdexcept>

namespace evd {

KhodamoradiFilter::KhodamoradiFilter(const Geometry& geometry, std::int64_t dt_us) : geometry_(geometry), dt_us_(dt_us) {
  if (dt_us < 1) throw std::invalid_argument("khodamoradi: dt must be at least 1 us");
  const Memory empty{std::numeric_limits<std::int64_t>::min() / 2, -10};
  columns_.assign(static_cast<std::size_t>(geometry.width), empty);
  rows_.assign(static_cast<std::size_t>(geometry.height), empty);
}

void KhodamoradiFilter::decide(std::span<const Event> events, std::span<Decision> out) {
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!geometry_.contains(e.x, e.y)) {
      out[i] = Decision{0.f, 0, 0};
      continue;
    }
    int support = 0;
    for (int x = std::max(0, e.x - 1); x <= std::min(geometry_.width - 1, e.x + 1); ++x) {
      const Memory& m = columns_[static_cast<std::size_t>(x)];
      support += e.t - m.t < dt_us_ && std::abs(m.at - e.y) <= 1;
    }
    for (int y = std::max(0, e.y - 1); y <= std::min(geometry_.height - 1, e.y + 1); ++y) {
      const Memory& m = rows_[static_cast<std::size_t>(y)];
      support += e.t - m.t < dt_us_ && std::abs(m.at - e.x) <= 1;
    }
    out[i] = Decision{static_cast<float>(support) / 6.f, static_cast<std::uint8_t>(support > 0), 1};
    columns_[static_cast<std::size_t>(e.x)] = {e.t, e.y};
    rows_[static_cast<std::size_t>(e.y)] = {e.t, e.x};
  }
}

std::string KhodamoradiFilter::describe() const { return "khodamoradi:dt=" + std::to_string(dt_us_); }

}  // namespace evd
