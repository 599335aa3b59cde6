// Beyond the paper: the model's score recalibrated by the stream's noise level and by the
// support an event has over a wider square than its graph. A graph shows how much support an event
// has, not how much support noise alone would give it; at 10 Hz/pixel of shot noise, noise events
// find neighbours by chance and the fixed threshold keeps too many. The stream's
// background-activity rate r (stages/noise_rate.hpp: events/s per pixel that no neighbour
// supported, over a trailing window) says how much chance support to expect; the counts c_d
// (stages/support_counts.hpp: how many of the (2R+1)^2 - 1 pixels around the event last fired
// with its polarity within window d, for several windows) say how much it has, over the whole
// square where the graph keeps only its N_max - 1 latest neighbours:
//
//   z = w0 l + w1 u + w2 l u + w3 + sum_d (a_d[c_d] + b_d[c_d] u),   u = ln(r + 0.1 Hz),
//   p'(real) = sigmoid(z)
//
// with l = logit1 - logit0 of the network and a_d[0] = b_d[0] = 0. The identity is w = (1, 0, 0, 0)
// with no count terms. Everything is fitted, the network frozen, by logistic regression on
// labelled graph samples (fit_noise_calibration).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace evd {

// How the rate is measured; a calibration holds only for the rate it was fitted on.
struct NoiseRateParams {
  // Chosen on the train split of the benchmark set among 100, 250, 500, 1000 and 2000 us and windows
  // of 30, 100 and 300 ms (`evdenoise model calibrate` reports both splits).
  std::int64_t support_us = 250;      // an event is unsupported when no 8-neighbour fired this recently
  std::int64_t window_us = 100'000;   // unsupported events are counted over this trailing window
  bool operator==(const NoiseRateParams&) const = default;
};

// How the support counts are taken; no windows: a calibration without count terms.
struct SupportCountParams {
  int radius = 0;                        // the square is (2 radius + 1)^2 pixels, 1..7
  std::vector<std::int64_t> windows_us;  // ascending, positive; at most kMaxWindows
  static constexpr std::size_t kMaxWindows = 16;
  // The shipped model's: a 9x9 square, wider than its graphs' 5x5, from STCF's timescale (a few
  // ms) to twice the graph's depth. Chosen on the benchmark set among radii 2-6 (the README says how).
  static SupportCountParams standard() { return {4, {500, 1000, 2000, 4000, 8000, 16000, 32000, 50000, 100000}}; }
  int max_count() const { return (2 * radius + 1) * (2 * radius + 1) - 1; }
  std::size_t windows() const { return windows_us.size(); }
  bool operator==(const SupportCountParams&) const = default;
};

struct NoiseCalibration {
  NoiseRateParams rate;
  std::array<double, 4> w{1, 0, 0, 0};
  SupportCountParams support;
  // a_d[c] at [2 (d (max_count + 1) + c)], b_d[c] right after it; empty without windows.
  std::vector<double> table;

  static constexpr double kRateOffsetHz = 0.1;  // keeps u finite on a stream with no unsupported event
  // z above; `counts` holds c_d for each of support's windows (empty when it has none).
  double logit(double l, double rate_hz, std::span<const std::uint8_t> counts = {}) const;

  // Metadata of a model file: "noise_calibration" = "w0 w1 w2 w3", "noise_support_us",
  // "noise_window_us"; with count terms also "support_radius", "support_windows_us" (the windows,
  // space-separated) and "support_table" (the table's numbers).
  void to_metadata(std::map<std::string, std::string>& meta) const;
  // std::nullopt when the file has no calibration; throws std::invalid_argument on bad values.
  static std::optional<NoiseCalibration> from_metadata(const std::map<std::string, std::string>& meta);
  static const std::vector<std::string>& metadata_keys();
};

// What the fit learns from, one entry per sample (all the same length): the network's logit
// differences, the rates, the labels (1 real), the counts (c_d of sample i at [i windows + d];
// empty for a fit without count terms) and weights (empty: all 1).
struct CalibrationSamples {
  std::span<const float> logit_diff, rate_hz;
  std::span<const std::uint8_t> labels, support_counts;
  std::span<const double> weights;
};

// Logistic regression of the labels on (l, u, l u, 1) and, with `support` windows, on one
// indicator per window and count (and its product with u), by Newton's method, with a light ridge
// that keeps counts seen in few samples near 0. Deterministic. Throws std::invalid_argument on
// empty input, a single class, lengths that differ or counts above support.max_count().
NoiseCalibration fit_noise_calibration(const CalibrationSamples& samples, const NoiseRateParams& rate, const SupportCountParams& support = {});

}  // namespace evd
