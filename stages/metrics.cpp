#include "stages/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>

namespace evd {

namespace {

Measure ratio(double num, double den) {
  if (den == 0) return std::nullopt;
  return num / den;
}

}  // namespace

std::string measure_text(const Measure& m, const char* format) {
  if (!m) return "undefined";
  char buf[48];
  std::snprintf(buf, sizeof buf, format, *m);
  return buf;
}

std::string percent(const Measure& m) { return m ? measure_text(*m * 100, "%.2f") + "%" : "undefined"; }

Measures measures(const Confusion& c) {
  const auto tp = static_cast<double>(c.tp), fp = static_cast<double>(c.fp), tn = static_cast<double>(c.tn), fn = static_cast<double>(c.fn);
  Measures m;
  m.accuracy = ratio(tp + tn, tp + fp + tn + fn);
  m.sr = ratio(tp, tp + fp);
  m.nr = ratio(fn, tn + fn);
  m.paper_snr = ratio(tp, fn);
  m.tpr = ratio(tp, tp + fn);
  m.tnr = ratio(tn, tn + fp);
  if (m.tnr) m.fpr = 1.0 - *m.tnr;
  if (m.tpr && m.tnr) m.balanced_accuracy = (*m.tpr + *m.tnr) / 2;
  m.f1 = ratio(2 * tp, 2 * tp + fp + fn);
  m.out_snr = ratio(tp, fp);
  if (m.out_snr && *m.out_snr > 0) m.snr_db = 10 * std::log10(*m.out_snr);
  return m;
}

WindowedConfusion::WindowedConfusion(std::int64_t start_us, std::int64_t width_us) : start_us_(start_us), width_us_(width_us) {
  if (width_us < 1) throw std::invalid_argument("windows must be at least 1 us wide");
}

void WindowedConfusion::add(std::int64_t t, bool real, bool kept) {
  if (t < start_us_) return;
  const auto k = static_cast<std::size_t>((t - start_us_) / width_us_);
  if (k >= windows_.size()) windows_.resize(k + 1);
  windows_[k].add(real, kept);
}

namespace {

Measure trapezoids(const std::vector<RocPoint>& points) {
  double area = 0;
  for (std::size_t i = 1; i < points.size(); ++i) area += (points[i].fpr - points[i - 1].fpr) * (points[i].tpr + points[i - 1].tpr) / 2;
  return area;
}

}  // namespace

Roc roc_from_scores(std::span<const float> scores, std::span<const std::uint8_t> labels) {
  Roc roc{RocKind::score_sweep, {}, std::nullopt};
  const std::size_t n = std::min(scores.size(), labels.size());
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return scores[a] > scores[b]; });
  double real = 0, noise = 0;
  for (std::size_t i = 0; i < n; ++i) (labels[i] == kReal ? real : noise) += 1;
  roc.points.push_back({0, 0});
  if (real == 0 || noise == 0) return roc;
  double tp = 0, fp = 0;
  // Lowering the threshold past each distinct score keeps every event that has it at once.
  for (std::size_t i = 0; i < n;) {
    const float s = scores[order[i]];
    for (; i < n && scores[order[i]] == s; ++i) (labels[order[i]] == kReal ? tp : fp) += 1;
    roc.points.push_back({fp / noise, tp / real});
  }
  roc.auc = trapezoids(roc.points);
  return roc;
}

Roc roc_from_settings(std::span<const Confusion> settings) {
  Roc roc{RocKind::parameter_sweep, {{0, 0}}, std::nullopt};
  bool defined = !settings.empty();
  for (const Confusion& c : settings) {
    const Measures m = measures(c);
    if (!m.tpr || !m.fpr) {
      defined = false;
      continue;
    }
    roc.points.push_back({*m.fpr, *m.tpr});
  }
  roc.points.push_back({1, 1});
  std::sort(roc.points.begin(), roc.points.end(), [](const RocPoint& a, const RocPoint& b) { return a.fpr != b.fpr ? a.fpr < b.fpr : a.tpr < b.tpr; });
  if (defined) roc.auc = trapezoids(roc.points);
  return roc;
}

Measure esr(std::span<const Event> events, const Geometry& geometry, std::size_t slice) {
  if (slice < 2 || !geometry.known()) return std::nullopt;
  const std::size_t slices = events.size() / slice;
  if (slices == 0) return std::nullopt;
  const std::size_t pixels = static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height);
  std::vector<std::uint32_t> count(pixels);
  const auto N = static_cast<double>(slice);
  const double M = std::floor(2 * N / 3);
  const double keep = 1 - M / N;
  double sum = 0;
  for (std::size_t s = 0; s < slices; ++s) {
    std::fill(count.begin(), count.end(), 0u);
    for (std::size_t i = s * slice; i < (s + 1) * slice; ++i)
      if (geometry.contains(events[i].x, events[i].y)) ++count[static_cast<std::size_t>(events[i].y) * static_cast<std::size_t>(geometry.width) + static_cast<std::size_t>(events[i].x)];
    double pairs = 0, unseen = 0;
    for (const std::uint32_t n : count) {
      pairs += static_cast<double>(n) * (static_cast<double>(n) - 1);
      unseen += std::pow(keep, static_cast<double>(n));
    }
    sum += std::sqrt(pairs / (N * (N - 1)) * (static_cast<double>(pixels) - unseen));
  }
  return sum / static_cast<double>(slices);
}

}  // namespace evd
