#include "stages/support_counts.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace evd {

namespace {
// Times are kept within [kNever, kRebaseAfterUs) of the base, so that an age (now - then) always
// fits in 32 bits, and a window is at most kRebaseAfterUs (18 minutes) long.
constexpr std::int32_t kNever = -(std::int32_t{1} << 30);
constexpr std::int64_t kRebaseAfterUs = std::int64_t{1} << 30;
}  // namespace

SupportCounter::SupportCounter(const Geometry& geometry, const SupportCountParams& params)
    : geometry_(geometry), radius_(params.radius), window_count_(params.windows_us.size()) {
  if (window_count_ == 0 || window_count_ > SupportCountParams::kMaxWindows) throw std::invalid_argument("support counts need 1 to 16 windows");
  if (radius_ < 1 || radius_ > 7) throw std::invalid_argument("support counts: the radius must be 1..7");
  for (std::size_t d = 0; d < window_count_; ++d) {
    if (params.windows_us[d] < 1 || (d > 0 && params.windows_us[d] <= params.windows_us[d - 1]))
      throw std::invalid_argument("support counts: the windows must be positive and ascending");
    windows_[static_cast<int>(d)] = static_cast<std::int32_t>(std::min(params.windows_us[d], kRebaseAfterUs));
  }
  stride_ = static_cast<std::size_t>(geometry.width + 2 * radius_);
  const std::size_t rows = static_cast<std::size_t>(geometry.height + 2 * radius_);
  for (auto& grid : last_) grid.assign(stride_ * rows, kNever);
  for (int dy = -radius_; dy <= radius_; ++dy)
    for (int dx = -radius_; dx <= radius_; ++dx)
      if (dx != 0 || dy != 0) offsets_.push_back(static_cast<std::ptrdiff_t>(dy) * static_cast<std::ptrdiff_t>(stride_) + dx);
}

void SupportCounter::count(std::span<const Event> events, std::span<std::uint8_t> counts) {
  const std::size_t D = window_count_;
  if (counts.size() < events.size() * D) throw std::invalid_argument("support counts: the output is shorter than the events times the windows");
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    std::uint8_t* out = counts.data() + i * D;
    std::fill(out, out + D, std::uint8_t{0});
    if (e.x < 0 || e.y < 0 || e.x >= geometry_.width || e.y >= geometry_.height) continue;
    if (!based_) {
      base_us_ = e.t;
      based_ = true;
    }
    if (e.t - base_us_ >= kRebaseAfterUs) rebase(e.t);
    const auto now = static_cast<std::int32_t>(e.t - base_us_);
    auto& grid = last_[e.p & 1];
    const std::size_t at = static_cast<std::size_t>(e.y + radius_) * stride_ + static_cast<std::size_t>(e.x + radius_);
    const Lanes within = support_at(grid, at, now);
    for (std::size_t d = 0; d < D; ++d) out[d] = static_cast<std::uint8_t>(within[d]);
    grid[at] = now;
  }
}

SupportCounter::Lanes SupportCounter::support_at(const std::vector<std::int32_t>& grid, std::size_t at, std::int32_t now) const {
  // Each neighbour's age against every window at once, as one vector of 16 lanes (the unused
  // windows 0, which no age is below): a broadcast, a compare and a subtract per neighbour,
  // where auto-vectorisation gathered across neighbours instead and was four times slower.
  Lanes within{};
  for (const std::ptrdiff_t offset : offsets_) {
    const std::int32_t age = now - grid[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(at) + offset)];
    within -= Lanes{} + age < windows_;  // true is -1 in a vector comparison
  }
  return within;
}

void SupportCounter::count_probe(const Event& e, std::span<std::uint8_t> out) const {
  const std::size_t D = window_count_;
  if (out.size() < D) throw std::invalid_argument("support counts: the output is shorter than the windows");
  std::fill(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(D), std::uint8_t{0});
  // Before the first event nothing has fired; a probe never moves the base, so a time past the
  // rebase horizon is read as the horizon (every window is shorter than it).
  if (!based_ || !geometry_.contains(e.x, e.y)) return;
  const auto now = static_cast<std::int32_t>(std::min<std::int64_t>(e.t - base_us_, kRebaseAfterUs - 1));
  const std::size_t at = static_cast<std::size_t>(e.y + radius_) * stride_ + static_cast<std::size_t>(e.x + radius_);
  const Lanes within = support_at(last_[e.p & 1], at, now);
  for (std::size_t d = 0; d < D; ++d) out[d] = static_cast<std::uint8_t>(within[d]);
}

// Times are 32-bit offsets from base_us_, so that both grids of a 346x260 sensor stay in L2; the
// base moves on before an offset could overflow, and times that fall off the range become never.
void SupportCounter::rebase(std::int64_t t) {
  const std::int64_t shift = t - base_us_;
  for (auto& grid : last_)
    for (auto& v : grid) v = static_cast<std::int32_t>(std::max<std::int64_t>(kNever, std::int64_t{v} - shift));
  base_us_ = t;
}

}  // namespace evd
