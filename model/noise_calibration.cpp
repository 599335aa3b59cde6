#include "model/noise_calibration.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace evd {

namespace {
Eigen::Vector4d inputs(double l, double rate_hz) {
  const double u = std::log(std::max(0.0, rate_hz) + NoiseCalibration::kRateOffsetHz);
  return {l, u, l * u, 1.0};
}

std::int64_t parse_positive(const std::map<std::string, std::string>& meta, const std::string& key) {
  const auto it = meta.find(key);
  if (it == meta.end()) throw std::invalid_argument("metadata '" + key + "' is missing (it goes with 'noise_calibration')");
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(it->second, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != it->second.size() || v < 1) throw std::invalid_argument("metadata '" + key + "' = '" + it->second + "' is not a positive integer");
  return v;
}
}  // namespace

double NoiseCalibration::logit(double l, double rate_hz) const {
  return Eigen::Map<const Eigen::Vector4d>(w.data()).dot(inputs(l, rate_hz));
}

void NoiseCalibration::to_metadata(std::map<std::string, std::string>& meta) const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g", w[0], w[1], w[2], w[3]);
  meta["noise_calibration"] = buf;
  meta["noise_support_us"] = std::to_string(rate.support_us);
  meta["noise_window_us"] = std::to_string(rate.window_us);
}

std::optional<NoiseCalibration> NoiseCalibration::from_metadata(const std::map<std::string, std::string>& meta) {
  const auto it = meta.find("noise_calibration");
  if (it == meta.end()) return std::nullopt;
  NoiseCalibration c;
  std::istringstream in(it->second);
  for (double& v : c.w)
    if (!(in >> v) || !std::isfinite(v)) throw std::invalid_argument("metadata 'noise_calibration' = '" + it->second + "' is not four finite numbers");
  std::string rest;
  if (in >> rest) throw std::invalid_argument("metadata 'noise_calibration' = '" + it->second + "' has more than four numbers");
  c.rate.support_us = parse_positive(meta, "noise_support_us");
  c.rate.window_us = parse_positive(meta, "noise_window_us");
  return c;
}

NoiseCalibration fit_noise_calibration(std::span<const float> logit_diff, std::span<const float> rate_hz, std::span<const std::uint8_t> labels,
                                       const NoiseRateParams& rate, std::span<const double> weights) {
  if (logit_diff.size() != rate_hz.size() || logit_diff.size() != labels.size() || (!weights.empty() && weights.size() != labels.size()))
    throw std::invalid_argument("noise calibration: logits, rates, labels and weights differ in length");
  std::size_t real = 0;
  for (const auto y : labels) real += y != 0;
  if (real == 0 || real == labels.size()) throw std::invalid_argument("noise calibration needs samples of both classes");
  NoiseCalibration c;
  c.rate = rate;
  // A whisper of ridge towards the identity keeps the Hessian invertible when the rates barely
  // vary (one stream, one noise level), without moving a well-posed fit.
  const double ridge = 1e-6 * static_cast<double>(labels.size());
  const Eigen::Vector4d identity(1, 0, 0, 0);
  const auto weight = [&](std::size_t i) { return weights.empty() ? 1.0 : weights[i]; };
  const auto log_likelihood = [&](const Eigen::Vector4d& w) {
    double sum = -0.5 * ridge * (w - identity).squaredNorm();
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const double z = w.dot(inputs(logit_diff[i], rate_hz[i]));
      // log sigmoid(z) for real, log sigmoid(-z) for noise, without overflow
      const double signed_z = labels[i] != 0 ? z : -z;
      sum -= weight(i) * (signed_z > 0 ? std::log1p(std::exp(-signed_z)) : -signed_z + std::log1p(std::exp(signed_z)));
    }
    return sum;
  };
  Eigen::Vector4d w = identity;
  double current = log_likelihood(w);
  // Newton's method, each step halved until the likelihood rises: a plain Newton step overshoots
  // when the start is far from the optimum and p(1-p) is tiny for confident samples.
  for (int iteration = 0; iteration < 100; ++iteration) {
    Eigen::Matrix4d hessian = ridge * Eigen::Matrix4d::Identity();
    Eigen::Vector4d gradient = -ridge * (w - identity);
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const Eigen::Vector4d x = inputs(logit_diff[i], rate_hz[i]);
      const double p = 1.0 / (1.0 + std::exp(-w.dot(x)));
      gradient += weight(i) * ((labels[i] != 0 ? 1.0 : 0.0) - p) * x;
      hessian += weight(i) * p * (1.0 - p) * x * x.transpose();
    }
    Eigen::Vector4d step = hessian.ldlt().solve(gradient);
    double next = log_likelihood(w + step);
    for (int halving = 0; halving < 40 && !(next >= current); ++halving) {
      step *= 0.5;
      next = log_likelihood(w + step);
    }
    if (!(next >= current)) break;
    w += step;
    const bool converged = next - current < 1e-12 * (1.0 + std::abs(current)) || step.norm() < 1e-10 * (1.0 + w.norm());
    current = next;
    if (converged) break;
  }
  for (int k = 0; k < 4; ++k) c.w[static_cast<std::size_t>(k)] = w[k];
  return c;
}

}  // namespace evd
