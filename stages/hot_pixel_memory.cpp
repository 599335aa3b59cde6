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
  row_bin_.assign(static_cast<std::size_t>(geometry.height), 0);  // the first event's bin is 0: empty rows are of it
}

void HotPixelMemory::enter_bin(std::int64_t t) {
  if (!started_) {
    started_ = true;
    first_t_ = t;
  }
  const std::int64_t n = std::max<std::int64_t>(0, t - first_t_) / params_.bin_us;
  bin_ = std::max(bin_, n);
  bin_end_ = first_t_ + (bin_ + 1) * params_.bin_us;
}

void HotPixelMemory::turn_over(std::size_t row) {
  // The row's previous bin is forgotten and its current one becomes the previous, or after a gap
  // of two bins or more both are forgotten.
  const bool next = row_bin_[row] + 1 == bin_;
  const auto first = cells_.begin() + static_cast<std::ptrdiff_t>(row * static_cast<std::size_t>(geometry_.width));
  for (auto c = first; c != first + geometry_.width; ++c) *c = next ? Cell{0, c->removed_current, 0, c->all_current} : Cell{};
  row_bin_[row] = bin_;
}

}  // namespace evd
