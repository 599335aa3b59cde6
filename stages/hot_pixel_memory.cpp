#include "stages/hot_pixel_memory.hpp"

#include <algorithm>
#include <stdexcept>

#include "stages/two_bin_rows.hpp"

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
  const auto width = static_cast<std::size_t>(geometry_.width);
  turn_over_row(std::span<Cell>(cells_).subspan(row * width, width), row_bin_[row], bin_);
}
}  // namespace evd
