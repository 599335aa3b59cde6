#include "stages/neighbourhood_index.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace evd {

namespace {
constexpr std::int64_t kEmpty = std::numeric_limits<std::int64_t>::min();
constexpr std::int32_t kEmptyOffset = TimeBase::kNever;  // older than any window
// A query looks back T from an offset >= 0; at most half the range, it never reaches "never".
constexpr std::int64_t kMaxDepth = TimeBase::kRange / 2;
}

NeighbourhoodIndex::NeighbourhoodIndex(const Geometry& geometry, const Window& window, std::vector<bool> answered_columns)
    : geometry_(geometry), window_(window), ring_(window.N_max - 1), last_t_(kEmpty) {
  if (!geometry.known()) throw std::invalid_argument("index needs a geometry");
  if (window.N_max < 1 || window.N_max > 64 || window.L < 1 || window.L > 7 || window.T_us < 1 || window.T_us > kMaxDepth) throw std::invalid_argument("bad window");
  if (!answered_columns.empty() && answered_columns.size() != static_cast<std::size_t>(geometry.width))
    throw std::invalid_argument("answered columns: " + std::to_string(answered_columns.size()) + " for a sensor " + std::to_string(geometry.width) + " wide");
  column_.assign(static_cast<std::size_t>(geometry.width), -1);
  for (std::size_t x = 0; x < column_.size(); ++x)
    if (answered_columns.empty() || answered_columns[x]) column_[x] = answered_width_++;
  const std::size_t pixels = static_cast<std::size_t>(answered_width_) * static_cast<std::size_t>(geometry.height);
  rings_.assign(pixels * static_cast<std::size_t>(ring_), Entry{kEmptyOffset, 0, 0, 0});
  head_.assign(pixels, 0);
}

std::size_t NeighbourhoodIndex::slot_of(int x, int y) const {
  return static_cast<std::size_t>(y) * static_cast<std::size_t>(answered_width_) + static_cast<std::size_t>(column_[static_cast<std::size_t>(x)]);
}

void NeighbourhoodIndex::insert(const Event& e) {
  // Stream order with non-decreasing time makes "newest first" the same as "latest in the
  // stream first", which is what a ring written at its head gives.
  if (e.t < last_t_) throw std::invalid_argument("index insert: time " + std::to_string(e.t) + " before " + std::to_string(last_t_));
  last_t_ = e.t;
  if (ring_ == 0) return;
  started_ = true;
  const std::int32_t offset = time_.offset_of(e.t, [this](std::int64_t delta) {
    for (Entry& entry : rings_) entry.t = TimeBase::shifted(entry.t, delta);
  });
  const int L = window_.L;
  std::size_t columns[15];
  int n_columns = 0;
  for (int x = std::max(0, e.x - L), x1 = std::min(geometry_.width - 1, e.x + L); x <= x1; ++x)
    if (const int c = column_[static_cast<std::size_t>(x)]; c >= 0) columns[n_columns++] = static_cast<std::size_t>(c);
  if (n_columns == 0) return;
  const auto ring = static_cast<std::uint8_t>(ring_);
  const Entry entry{offset, e.x, static_cast<std::uint16_t>(e.y), static_cast<std::uint16_t>(e.p & 1)};
  const auto width = static_cast<std::size_t>(answered_width_);
  const int y0 = std::max(0, e.y - L), y1 = std::min(geometry_.height - 1, e.y + L);
  std::uint8_t* heads = head_.data() + static_cast<std::size_t>(y0) * width;
  Entry* rings = rings_.data() + static_cast<std::size_t>(y0) * width * ring;
  for (int y = y0; y <= y1; ++y, heads += width, rings += width * ring)
    for (int c = 0; c < n_columns; ++c) {
      std::uint8_t& head = heads[columns[c]];
      head = head == 0 ? static_cast<std::uint8_t>(ring - 1) : static_cast<std::uint8_t>(head - 1);
      rings[columns[c] * ring + head] = entry;
    }
}

void NeighbourhoodIndex::prefetch_query(const Event& e) const {
  if (ring_ == 0 || column_[static_cast<std::size_t>(e.x)] < 0) return;
  const std::size_t pixel = slot_of(e.x, e.y);
  const Entry* ring = &rings_[pixel * static_cast<std::size_t>(ring_)];
  __builtin_prefetch(&head_[pixel]);
  __builtin_prefetch(ring);
  __builtin_prefetch(ring + ring_ - 1);
}

void NeighbourhoodIndex::query(const Event& e, std::vector<Neighbour>& out) const {
  out.clear();
  if (column_[static_cast<std::size_t>(e.x)] < 0) throw std::invalid_argument("index query at column " + std::to_string(e.x) + ", which this index does not answer");
  if (ring_ == 0 || !started_) return;
  const std::int64_t oldest = e.t - window_.T_us - time_.base();  // as an offset; may exceed 32 bits
  const std::size_t pixel = slot_of(e.x, e.y);
  const Entry* ring = &rings_[pixel * static_cast<std::size_t>(ring_)];
  int k = head_[pixel];
  for (int n = 0; n < ring_; ++n) {
    const Entry& n_entry = ring[k];
    if (n_entry.t < oldest) break;  // older ones follow, and empty entries are older than all
    out.push_back({time_.base() + n_entry.t, static_cast<std::int16_t>(n_entry.x - e.x), static_cast<std::int16_t>(n_entry.y - e.y),
                   static_cast<std::uint8_t>(n_entry.p)});
    if (++k == ring_) k = 0;
  }
}

}  // namespace evd
