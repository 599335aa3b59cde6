// Noise as a Poisson process over the sensor's pixels, the one helper of the three generators (the
// synthetic scene, the DVS simulator and noise injection): events come at the sum of the pixels'
// rates, each on a pixel drawn in proportion to its rate. Windows are filled at once
// (append_window) or the process is walked event by event (gap_us, then pixel).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numeric>
#include <random>
#include <span>

#include <evdenoise/event.hpp>

namespace evd {

class PixelPoisson {
 public:
  PixelPoisson() = default;  // silent: no events
  // `pixels` pixels, each at `rate_hz`.
  PixelPoisson(std::size_t pixels, double rate_hz)
      : total_hz_(pixels > 0 ? rate_hz * static_cast<double>(pixels) : 0), uniform_(0, pixels > 0 ? pixels - 1 : 0) {}
  // One rate per pixel (Hz, none negative).
  explicit PixelPoisson(std::span<const double> rate_hz)
      : total_hz_(std::accumulate(rate_hz.begin(), rate_hz.end(), 0.0)), by_rate_(rate_hz.begin(), rate_hz.end()), weighted_(true) {}

  double total_hz() const { return total_hz_; }
  bool silent() const { return !(total_hz_ > 0); }

  // The pixel of the next event: its index among the rates.
  template <class Rng>
  std::size_t pixel(Rng& rng) {
    return weighted_ ? by_rate_(rng) : uniform_(rng);
  }
  // The wait for the next event, in microseconds.
  template <class Rng>
  double gap_us(Rng& rng) const {
    return std::exponential_distribution<double>(total_hz_)(rng) * 1e6;
  }
  // Every event of [t0_us, t1_us) (t1_us > t0_us) in one go, given to emit(Event) in the order drawn (times not
  // sorted): pixel by rate (row-major over `width`), time uniform, ON and OFF alike likely.
  template <class Rng, class Emit>
  void append_window(double t0_us, double t1_us, int width, Rng& rng, Emit&& emit) {
    if (silent()) return;
    const double seconds = (t1_us - t0_us) * 1e-6;
    std::uniform_real_distribution<double> when(t0_us, t1_us);
    std::bernoulli_distribution polarity(0.5);
    const auto w = static_cast<std::size_t>(width);
    for (int n = std::poisson_distribution<int>(total_hz_ * seconds)(rng); n > 0; --n) {
      const std::size_t p = pixel(rng);
      emit(Event{static_cast<std::int64_t>(std::floor(when(rng))), static_cast<std::int16_t>(p % w), static_cast<std::int16_t>(p / w),
                 static_cast<std::uint8_t>(polarity(rng))});
    }
  }

 private:
  double total_hz_ = 0;
  std::discrete_distribution<std::size_t> by_rate_;
  std::uniform_int_distribution<std::size_t> uniform_;
  bool weighted_ = false;
};

}  // namespace evd
