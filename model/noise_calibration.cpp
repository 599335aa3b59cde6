#include "model/noise_calibration.hpp"

#include "model/metadata.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace evd {

namespace {
double rate_input(double rate_hz) { return std::log(std::max(0.0, rate_hz) + NoiseCalibration::kRateOffsetHz); }

std::int64_t parse_positive(const std::map<std::string, std::string>& meta, const std::string& key) {
  return metadata_integer(meta, key, "it goes with 'noise_calibration'", 1);
}

template <typename T>
std::vector<T> parse_numbers(const std::string& key, const std::string& text) {
  std::vector<T> out;
  std::istringstream in(text);
  T v{};
  while (in >> v) out.push_back(v);
  if (!in.eof()) throw std::invalid_argument("metadata '" + key + "' holds something that is not a number");
  return out;
}

void check_support(const SupportCountParams& s) {
  if (s.windows_us.empty()) return;
  if (s.radius < 1 || s.radius > 7) throw std::invalid_argument("support counts: the radius must be 1..7, not " + std::to_string(s.radius));
  if (s.windows_us.size() > SupportCountParams::kMaxWindows) throw std::invalid_argument("support counts: more than 16 windows");
  for (std::size_t d = 0; d < s.windows_us.size(); ++d)
    if (s.windows_us[d] < 1 || (d > 0 && s.windows_us[d] <= s.windows_us[d - 1]))
      throw std::invalid_argument("support counts: the windows must be positive and ascending");
}

std::size_t table_size(const SupportCountParams& s) { return 2 * s.windows() * static_cast<std::size_t>(s.max_count() + 1); }

// The regression's inputs of one sample, sparse: (l, u, l u, 1) at 0..3, then for each window d
// whose count c is not 0 the indicator of (d, c) and its product with u.
struct SparseInputs {
  std::array<std::uint32_t, 4 + 2 * SupportCountParams::kMaxWindows> index{};
  std::array<double, 4 + 2 * SupportCountParams::kMaxWindows> value{};
  std::size_t size = 0;
  double dot(const Eigen::VectorXd& w) const {
    double z = 0;
    for (std::size_t k = 0; k < size; ++k) z += w[index[k]] * value[k];
    return z;
  }
};
std::size_t table_slot(std::size_t d, int c, int max_count) { return 2 * (d * static_cast<std::size_t>(max_count + 1) + static_cast<std::size_t>(c)); }
}  // namespace

double NoiseCalibration::logit(double l, double rate_hz, std::span<const std::uint8_t> counts) const {
  const double u = rate_input(rate_hz);
  double z = w[0] * l + w[1] * u + w[2] * l * u + w[3];
  const int m = support.max_count();
  for (std::size_t d = 0; d < support.windows() && d < counts.size(); ++d) {
    const std::size_t slot = table_slot(d, std::min<int>(counts[d], m), m);
    z += table[slot] + table[slot + 1] * u;
  }
  return z;
}

const std::vector<std::string>& NoiseCalibration::metadata_keys() {
  static const std::vector<std::string> keys = {"noise_calibration", "noise_support_us", "noise_window_us",
                                                "support_radius", "support_windows_us", "support_table"};
  return keys;
}

void NoiseCalibration::to_metadata(std::map<std::string, std::string>& meta) const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g %.17g", w[0], w[1], w[2], w[3]);
  meta["noise_calibration"] = buf;
  meta["noise_support_us"] = std::to_string(rate.support_us);
  meta["noise_window_us"] = std::to_string(rate.window_us);
  if (support.windows_us.empty()) return;
  meta["support_radius"] = std::to_string(support.radius);
  std::string windows, numbers;
  for (const auto v : support.windows_us) windows += (windows.empty() ? "" : " ") + std::to_string(v);
  for (const double v : table) {
    std::snprintf(buf, sizeof buf, "%s%.9g", numbers.empty() ? "" : " ", v);
    numbers += buf;
  }
  meta["support_windows_us"] = windows;
  meta["support_table"] = numbers;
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
  const auto windows = meta.find("support_windows_us");
  if (windows == meta.end()) {
    if (meta.count("support_radius") || meta.count("support_table"))
      throw std::invalid_argument("metadata 'support_radius' or 'support_table' without 'support_windows_us'");
    return c;
  }
  c.support.radius = static_cast<int>(parse_positive(meta, "support_radius"));
  c.support.windows_us = parse_numbers<std::int64_t>("support_windows_us", windows->second);
  if (c.support.windows_us.empty()) throw std::invalid_argument("metadata 'support_windows_us' is empty");
  check_support(c.support);
  const auto table = meta.find("support_table");
  if (table == meta.end()) throw std::invalid_argument("metadata 'support_table' is missing (it goes with 'support_windows_us')");
  c.table = parse_numbers<double>("support_table", table->second);
  if (c.table.size() != table_size(c.support))
    throw std::invalid_argument("metadata 'support_table' has " + std::to_string(c.table.size()) + " numbers where " +
                                std::to_string(c.support.windows()) + " windows of counts 0.." + std::to_string(c.support.max_count()) + " need " +
                                std::to_string(table_size(c.support)));
  for (const double v : c.table)
    if (!std::isfinite(v)) throw std::invalid_argument("metadata 'support_table' holds a number that is not finite");
  return c;
}

NoiseCalibration fit_noise_calibration(const CalibrationSamples& s, const NoiseRateParams& rate, const SupportCountParams& support) {
  check_support(support);
  const std::size_t n = s.labels.size();
  const std::size_t windows = support.windows();
  if (s.logit_diff.size() != n || s.rate_hz.size() != n || (!s.weights.empty() && s.weights.size() != n) || s.support_counts.size() != n * windows)
    throw std::invalid_argument("noise calibration: logits, rates, labels, counts and weights differ in length");
  std::size_t real = 0;
  for (const auto y : s.labels) real += y != 0;
  if (real == 0 || real == n) throw std::invalid_argument("noise calibration needs samples of both classes");
  const int m = support.max_count();
  for (const auto c : s.support_counts)
    if (c > m) throw std::invalid_argument("noise calibration: a count of " + std::to_string(c) + " in a square of " + std::to_string(m) + " neighbours");

  // Parameters: w at 0..3, then the table's entries for counts 1..m (count 0 is the reference).
  const std::size_t params = 4 + table_size(support);
  const auto inputs = [&](std::size_t i) {
    SparseInputs x;
    const double l = s.logit_diff[i], u = rate_input(s.rate_hz[i]);
    for (const double v : {l, u, l * u, 1.0}) {
      x.index[x.size] = static_cast<std::uint32_t>(x.size);
      x.value[x.size++] = v;
    }
    for (std::size_t d = 0; d < windows; ++d) {
      const int c = s.support_counts[i * windows + d];
      if (c == 0) continue;
      const auto slot = static_cast<std::uint32_t>(4 + table_slot(d, c, m));
      x.index[x.size] = slot;
      x.value[x.size++] = 1.0;
      x.index[x.size] = slot + 1;
      x.value[x.size++] = u;
    }
    return x;
  };
  // A whisper of ridge towards the identity keeps the Hessian invertible when the rates barely
  // vary (one stream, one noise level), without moving a well-posed fit; the table's entries get
  // the weight of one sample towards 0, so that a count that only a handful of samples show (say
  // 24 of 24 neighbours within 0.5 ms) cannot run off to infinity on them.
  const double ridge_w = 1e-6 * static_cast<double>(n), ridge_table = 1.0;
  Eigen::VectorXd prior = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(params));
  prior[0] = 1;
  Eigen::VectorXd ridge = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(params), ridge_table);
  ridge.head<4>().setConstant(ridge_w);
  const auto weight = [&](std::size_t i) { return s.weights.empty() ? 1.0 : s.weights[i]; };
  std::vector<SparseInputs> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = inputs(i);
  const auto log_likelihood = [&](const Eigen::VectorXd& w) {
    double sum = -0.5 * (ridge.array() * (w - prior).array().square()).sum();
    for (std::size_t i = 0; i < n; ++i) {
      const double z = x[i].dot(w);
      // log sigmoid(z) for real, log sigmoid(-z) for noise, without overflow
      const double signed_z = s.labels[i] != 0 ? z : -z;
      sum -= weight(i) * (signed_z > 0 ? std::log1p(std::exp(-signed_z)) : -signed_z + std::log1p(std::exp(signed_z)));
    }
    return sum;
  };
  Eigen::VectorXd w = prior;
  double current = log_likelihood(w);
  // Newton's method, each step halved until the likelihood rises: a plain Newton step overshoots
  // when the start is far from the optimum and p(1-p) is tiny for confident samples.
  for (int iteration = 0; iteration < 100; ++iteration) {
    Eigen::MatrixXd hessian = ridge.asDiagonal();
    Eigen::VectorXd gradient = -(ridge.array() * (w - prior).array()).matrix();
    for (std::size_t i = 0; i < n; ++i) {
      const SparseInputs& xi = x[i];
      const double p = 1.0 / (1.0 + std::exp(-xi.dot(w)));
      const double g = weight(i) * ((s.labels[i] != 0 ? 1.0 : 0.0) - p), h = weight(i) * p * (1.0 - p);
      for (std::size_t a = 0; a < xi.size; ++a) {
        gradient[xi.index[a]] += g * xi.value[a];
        for (std::size_t b = 0; b <= a; ++b) hessian(xi.index[a], xi.index[b]) += h * xi.value[a] * xi.value[b];
      }
    }
    // Indices ascend within a sample, so the sums above filled the lower triangle.
    Eigen::VectorXd step = hessian.selfadjointView<Eigen::Lower>().ldlt().solve(gradient);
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
  NoiseCalibration c;
  c.rate = rate;
  c.support = support;
  for (int k = 0; k < 4; ++k) c.w[static_cast<std::size_t>(k)] = w[k];
  c.table.assign(w.data() + 4, w.data() + w.size());
  return c;
}

}  // namespace evd
