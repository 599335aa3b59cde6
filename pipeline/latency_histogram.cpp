#include <evdenoise/latency_histogram.hpp>

#include <algorithm>
#include <bit>
#include <cmath>

namespace evd {

namespace {

constexpr int kSubBits = 7;  // 128 buckets to each power of two
constexpr std::uint64_t kSub = std::uint64_t{1} << kSubBits;

// Values below 2 * kSub have a bucket each; above, a power of two [2^k, 2^(k+1)) is split into kSub.
std::size_t bucket_of(std::uint64_t v) {
  if (v < 2 * kSub) return static_cast<std::size_t>(v);
  const int shift = std::bit_width(v) - (kSubBits + 1);
  return static_cast<std::size_t>((static_cast<std::uint64_t>(shift) << kSubBits) + (v >> shift));
}

double middle_of(std::size_t bucket) {
  if (bucket < 2 * kSub) return static_cast<double>(bucket);
  const int shift = static_cast<int>(bucket >> kSubBits) - 1;
  const std::uint64_t low = (bucket - (static_cast<std::uint64_t>(shift) << kSubBits)) << shift;
  return static_cast<double>(low) + static_cast<double>((std::uint64_t{1} << shift) - 1) / 2.0;
}

}  // namespace

void LatencyHistogram::add(std::int64_t ns, std::uint64_t count) {
  if (count == 0) return;
  const std::uint64_t v = ns < 0 ? 0 : static_cast<std::uint64_t>(ns);
  const std::size_t b = bucket_of(v);
  if (b >= buckets_.size()) buckets_.resize(b + 1, 0);
  buckets_[b] += count;
  count_ += count;
  max_ = std::max(max_, static_cast<std::int64_t>(v));
}

double LatencyHistogram::quantile_ns(double q) const {
  if (count_ == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  const auto rank = static_cast<std::uint64_t>(std::floor(q * static_cast<double>(count_ - 1))) + 1;
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < buckets_.size(); ++b) {
    seen += buckets_[b];
    if (seen >= rank) return std::min(middle_of(b), static_cast<double>(max_));
  }
  return static_cast<double>(max_);
}

std::vector<std::pair<double, std::uint64_t>> LatencyHistogram::buckets() const {
  std::vector<std::pair<double, std::uint64_t>> out;
  for (std::size_t b = 0; b < buckets_.size(); ++b)
    if (buckets_[b] > 0) out.emplace_back(middle_of(b), buckets_[b]);
  return out;
}

}  // namespace evd
