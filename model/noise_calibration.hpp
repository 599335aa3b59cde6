// Beyond the paper: the model's score recalibrated by the stream's noise level. A graph shows
// how much support an event has, not how much support noise alone would give it; at 10 Hz/pixel
// of shot noise, noise events find neighbours by chance and the fixed threshold keeps too many.
// The stream's background-activity rate r (stages/noise_rate.hpp: events/s per pixel that no
// neighbour supported, over a trailing window) says how much chance support to expect:
//
//   z = w0 l + w1 u + w2 l u + w3,   u = ln(r + 0.1 Hz),   p'(real) = sigmoid(z)
//
// with l = logit1 - logit0 of the network. The identity is w = (1, 0, 0, 0). The weights are
// fitted, the network frozen, by logistic regression on labelled graph samples (fit_noise_calibration).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>

namespace evd {

// How the rate is measured; a calibration holds only for the rate it was fitted on.
struct NoiseRateParams {
  // Chosen on the train split of the benchmark set among 100, 250, 500, 1000 and 2000 us and windows
  // of 30, 100 and 300 ms (`evdenoise model calibrate` reports both splits).
  std::int64_t support_us = 250;      // an event is unsupported when no 8-neighbour fired this recently
  std::int64_t window_us = 100'000;   // unsupported events are counted over this trailing window
  bool operator==(const NoiseRateParams&) const = default;
};

struct NoiseCalibration {
  NoiseRateParams rate;
  std::array<double, 4> w{1, 0, 0, 0};

  static constexpr double kRateOffsetHz = 0.1;  // keeps u finite on a stream with no unsupported event
  double logit(double l, double rate_hz) const;  // z above

  // Metadata of a model file: "noise_calibration" = "w0 w1 w2 w3", "noise_support_us", "noise_window_us".
  void to_metadata(std::map<std::string, std::string>& meta) const;
  // std::nullopt when the file has no calibration; throws std::invalid_argument on bad values.
  static std::optional<NoiseCalibration> from_metadata(const std::map<std::string, std::string>& meta);
};

// Logistic regression of `labels` (1 real) on (l, u, l u, 1) by Newton's method, over the given
// network logit differences and rates (same length), each sample weighted by `weights` (empty:
// all 1). Deterministic. Throws std::invalid_argument on empty input or a single class.
NoiseCalibration fit_noise_calibration(std::span<const float> logit_diff, std::span<const float> rate_hz,
                                       std::span<const std::uint8_t> labels, const NoiseRateParams& rate,
                                       std::span<const double> weights = {});

}  // namespace evd
