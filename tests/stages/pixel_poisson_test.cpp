// The generators' one Poisson process: events at the sum of the pixels' rates, each pixel's share
// in proportion to its rate, and the same draws from the same seed.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "stages/pixel_poisson.hpp"

namespace evd {
namespace {

TEST(PixelPoisson, AWindowHoldsTheTotalRateTimesItsLengthSpreadByRate) {
  const std::vector<double> rate{1000, 3000, 0, 6000};  // Hz; a 2x2 sensor
  PixelPoisson process(rate);
  EXPECT_DOUBLE_EQ(process.total_hz(), 10000);
  std::mt19937_64 rng(7);
  std::vector<int> per_pixel(4, 0);
  long events = 0;
  for (int window = 0; window < 200; ++window)
    process.append_window(window * 1e4, (window + 1) * 1e4, 2, rng, [&](const Event& e) {
      ASSERT_GE(e.t, window * 10000);
      ASSERT_LT(e.t, (window + 1) * 10000);
      ++per_pixel[static_cast<std::size_t>(e.y * 2 + e.x)];
      ++events;
    });
  // 200 windows of 10 ms at 10 kHz: 20000 expected, sd 141.
  EXPECT_NEAR(static_cast<double>(events), 20000, 600);
  EXPECT_EQ(per_pixel[2], 0);
  EXPECT_NEAR(per_pixel[1] / static_cast<double>(per_pixel[0]), 3.0, 0.3);
  EXPECT_NEAR(per_pixel[3] / static_cast<double>(per_pixel[0]), 6.0, 0.6);
}

TEST(PixelPoisson, GapsAverageTheInverseTotalRate) {
  PixelPoisson process(100, 50.0);  // 100 pixels at 50 Hz: 5 kHz, 200 us apart on average
  std::mt19937_64 rng(3);
  double sum = 0;
  for (int i = 0; i < 20000; ++i) sum += process.gap_us(rng);
  EXPECT_NEAR(sum / 20000, 200.0, 6.0);
  for (int i = 0; i < 1000; ++i) ASSERT_LT(process.pixel(rng), 100u);
}

TEST(PixelPoisson, ASilentProcessDrawsNothing) {
  PixelPoisson silent;
  EXPECT_TRUE(silent.silent());
  EXPECT_TRUE(PixelPoisson(10, 0.0).silent());
  std::mt19937_64 rng(1), untouched(1);
  silent.append_window(0, 1e6, 4, rng, [](const Event&) { FAIL() << "an event from a silent process"; });
  EXPECT_EQ(rng(), untouched());
}

TEST(PixelPoisson, TheSameSeedGivesTheSameEvents) {
  const std::vector<double> rate{5, 1, 2, 8, 4, 4};
  std::vector<Event> first, second;
  for (std::vector<Event>* out : {&first, &second}) {
    std::mt19937_64 rng(11);
    PixelPoisson(rate).append_window(0, 1e6, 3, rng, [&](const Event& e) { out->push_back(e); });
  }
  ASSERT_FALSE(first.empty());
  EXPECT_EQ(first, second);
}

}  // namespace
}  // namespace evd
