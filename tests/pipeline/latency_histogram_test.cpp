// The latency histogram: counts are kept exactly, quantiles fall within 0.8 % of the values they
// stand for (against a sorted list), and a count of n is n single events.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include <evdenoise/latency_histogram.hpp>

namespace evd {
namespace {

TEST(LatencyHistogram, EmptyGivesZeros) {
  const LatencyHistogram h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.max_ns(), 0);
  EXPECT_EQ(h.quantile_ns(0.5), 0.0);
}

TEST(LatencyHistogram, SmallValuesAreExact) {
  LatencyHistogram h;
  for (int v = 0; v < 256; ++v) h.add(v);
  EXPECT_EQ(h.count(), 256u);
  EXPECT_EQ(h.max_ns(), 255);
  EXPECT_EQ(h.quantile_ns(0.0), 0.0);
  EXPECT_EQ(h.quantile_ns(1.0), 255.0);
  EXPECT_EQ(h.quantile_ns(0.5), 127.0);  // the floor(0.5 * 255) + 1 = 128th smallest
  h.add(-5);                             // a clock that went back counts as 0
  EXPECT_EQ(h.count(), 257u);
  EXPECT_EQ(h.quantile_ns(0.0), 0.0);
}

TEST(LatencyHistogram, QuantilesWithinTheBucketPrecisionOfASortedList) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> latency(std::log(20'000.0), 2.0);  // 20 us, spread over decades
  std::vector<std::int64_t> values;
  LatencyHistogram h;
  for (int i = 0; i < 100'000; ++i) {
    const auto v = static_cast<std::int64_t>(latency(rng));
    values.push_back(v);
    h.add(v);
  }
  std::sort(values.begin(), values.end());
  ASSERT_EQ(h.count(), values.size());
  EXPECT_EQ(h.max_ns(), values.back());
  for (const double q : {0.0, 0.01, 0.25, 0.5, 0.9, 0.99, 0.999, 1.0}) {
    const double exact = static_cast<double>(values[static_cast<std::size_t>(q * static_cast<double>(values.size() - 1))]);
    EXPECT_NEAR(h.quantile_ns(q), exact, std::max(0.5, exact / 128.0)) << "q " << q;
  }
}

TEST(LatencyHistogram, CountsAdd) {
  LatencyHistogram a, one_by_one;
  a.add(1'000, 3);
  a.add(5'000'000, 1);
  a.add(70'000, 2);
  a.add(0, 0);  // nothing
  for (const auto& [v, n] : {std::pair{1'000, 3}, std::pair{5'000'000, 1}, std::pair{70'000, 2}})
    for (int i = 0; i < n; ++i) one_by_one.add(v);
  EXPECT_EQ(a.count(), 6u);
  EXPECT_EQ(a.max_ns(), 5'000'000);
  for (const double q : {0.0, 0.4, 0.6, 0.8, 1.0}) EXPECT_EQ(a.quantile_ns(q), one_by_one.quantile_ns(q)) << "q " << q;
  EXPECT_NEAR(a.quantile_ns(0.0), 1'000, 1'000 / 128.0);
  EXPECT_NEAR(a.quantile_ns(0.7), 70'000, 70'000 / 128.0);
  EXPECT_NEAR(a.quantile_ns(1.0), 5'000'000, 5'000'000 / 128.0);
}

}  // namespace
}  // namespace evd
