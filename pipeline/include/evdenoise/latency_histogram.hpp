// The latencies of any number of events in constant memory (about 60 KB at most): counts in
// log-linear buckets, exact below 128 ns and 128 buckets to each power of two above, so that a
// quantile is within 0.8 % of the latency it stands for. Recording costs an increment, not a
// stored number per event, so that measuring latency does not slow what it measures.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

namespace evd {

class LatencyHistogram {
 public:
  // `count` events of latency `ns` (negative counts as 0).
  void add(std::int64_t ns, std::uint64_t count = 1);

  std::uint64_t count() const { return count_; }
  std::int64_t max_ns() const { return max_; }  // exact; 0 when empty
  // The latency that the floor(q * (count - 1)) + 1-th smallest falls in, q in [0, 1] (the
  // middle of its bucket, within 0.8 % of it); 0 when empty.
  double quantile_ns(double q) const;
  // Every bucket that holds events: the middle of its range (ns) and its count, shortest first.
  std::vector<std::pair<double, std::uint64_t>> buckets() const;

 private:
  std::vector<std::uint64_t> buckets_;  // grown to the largest bucket used
  std::uint64_t count_ = 0;
  std::int64_t max_ = 0;
};

}  // namespace evd
