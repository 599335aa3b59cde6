#include "stages/hot_pixel_memory.hpp"

#include <algorithm>
#include <limits>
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

std::uint32_t HotPixelMemory::enter_bin(std::int64_t t) {
  if (!started_) {
    started_ = true;
    first_t_ = t;
  }
  const std::int64_t n = std::max<std::int64_t>(0, t - first_t_) / params_.bin_us;
  bin_end_ = first_t_ + (n + 1) * params_.bin_us;
  bin_ = static_cast<std::uint32_t>(std::min<std::int64_t>(n + 2, std::numeric_limits<std::uint32_t>::max()));
  return bin_;
}

bool HotPixelMemory::decide(const Event& e, bool model_keep) {
  if (!geometry_.contains(e.x, e.y)) return model_keep;
  const std::uint32_t bin = started_ && e.t < bin_end_ ? bin_ : enter_bin(e.t);
  Cell& c = cells_[static_cast<std::size_t>(e.y) * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(e.x)];
  if (c.bin != bin) {
    const bool next = c.bin + 1 == bin;
    c.removed_previous = next ? c.removed_current : 0;
    c.all_previous = next ? c.all_current : 0;
    c.removed_current = c.all_current = 0;
    c.bin = bin;
  }
  constexpr std::uint16_t kMost = std::numeric_limits<std::uint16_t>::max();
  const double removed = static_cast<double>(c.removed_current) + c.removed_previous, all = static_cast<double>(c.all_current) + c.all_previous;
  if (c.all_current < kMost) ++c.all_current;
  if (!model_keep) {
    if (c.removed_current < kMost) ++c.removed_current;
    return false;
  }
  return !(removed >= params_.min_removed && removed >= params_.min_share * all);
}

}  // namespace evd
