#include "stages/hot_pixel_memory.hpp"

#include <algorithm>
#include <stdexcept>

namespace evd {

HotPixelMemory::HotPixelMemory(const Geometry& geometry, const HotPixelMemoryParams& params)
    : geometry_(geometry), params_(params) {
  if (!geometry.known()) throw std::invalid_argument("hot-pixel memory: the sensor's geometry is needed");
  if (!params.on()) throw std::invalid_argument("hot-pixel memory: min_removed must be at least 1");
  if (params.bin_us < 1) throw std::invalid_argument("hot-pixel memory: the bin must be at least 1 us");
  if (!(params.min_share >= 0 && params.min_share <= 1)) throw std::invalid_argument("hot-pixel memory: the share must be in [0, 1]");
  cells_.resize(static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height));
}

void HotPixelMemory::enter_bin(std::int64_t t) {
  if (!started_) {
    started_ = true;
    first_t_ = t;
  }
  const std::int64_t n = std::max<std::int64_t>(0, t - first_t_) / params_.bin_us;
  const std::int64_t steps = n - bin_;
  bin_ = n;
  bin_end_ = first_t_ + (n + 1) * params_.bin_us;
  if (steps <= 0) return;
  // The previous bin's counts are forgotten; the current ones become the previous (or, after a
  // gap of two bins or more, are forgotten too).
  for (Cell& c : cells_) c = steps == 1 ? Cell{0, c.removed_current, 0, c.all_current} : Cell{};
}

}  // namespace evd
