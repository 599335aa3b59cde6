#include "stages/noise_injection.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace evd {

namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("noise injection: " + what);
}

constexpr double kNever = std::numeric_limits<double>::infinity();

}  // namespace

NoiseInjector::NoiseInjector(const Geometry& geometry, const NoiseSpec& spec) : geometry_(geometry), spec_(spec), rng_(spec.seed) {
  require(geometry.known(), "the sensor geometry is unknown");
  const auto rate_ok = [](double r) { return std::isfinite(r) && r >= 0; };
  require(rate_ok(spec.shot_rate_hz), "shot rate must be a finite rate >= 0 Hz, not " + std::to_string(spec.shot_rate_hz));
  require(rate_ok(spec.leak_rate_hz), "leak rate must be a finite rate >= 0 Hz, not " + std::to_string(spec.leak_rate_hz));
  require(rate_ok(spec.hot_rate_hz), "hot-pixel rate must be a finite rate >= 0 Hz, not " + std::to_string(spec.hot_rate_hz));
  require(rate_ok(spec.rate_spread_decades), "rate spread must be >= 0 decades, not " + std::to_string(spec.rate_spread_decades));
  require(rate_ok(spec.leak_jitter), "leak jitter must be >= 0, not " + std::to_string(spec.leak_jitter));
  const std::size_t pixels = static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height);
  require(spec.hot_pixels >= 0 && static_cast<std::size_t>(spec.hot_pixels) <= pixels,
          std::to_string(spec.hot_pixels) + " hot pixels on a sensor of " + std::to_string(pixels));

  // Log-normal per-pixel rates, scaled so that their mean over the sensor is the requested rate
  // (10^(s Z) alone has mean 10^(s^2 ln 10 / 2): twice the rate at s = 0.5).
  shot_rate_.resize(pixels);
  std::normal_distribution<double> z;
  for (double& r : shot_rate_) r = std::pow(10.0, spec.rate_spread_decades * z(rng_));
  const double mean = std::accumulate(shot_rate_.begin(), shot_rate_.end(), 0.0) / static_cast<double>(pixels);
  for (double& r : shot_rate_) r *= spec.shot_rate_hz / mean;
  shot_total_hz_ = spec.shot_rate_hz * static_cast<double>(pixels);
  if (shot_total_hz_ > 0) shot_pixel_ = std::discrete_distribution<std::uint32_t>(shot_rate_.begin(), shot_rate_.end());

  std::vector<std::uint32_t> all(pixels);
  std::iota(all.begin(), all.end(), 0u);
  for (int i = 0; i < spec.hot_pixels; ++i) {
    std::uniform_int_distribution<std::size_t> pick(static_cast<std::size_t>(i), pixels - 1);
    std::swap(all[static_cast<std::size_t>(i)], all[pick(rng_)]);
  }
  hot_.assign(all.begin(), all.begin() + spec.hot_pixels);
}

double NoiseInjector::next_leak_period_us() {
  const double period = 1e6 / spec_.leak_rate_hz;
  std::normal_distribution<double> jitter(1.0, spec_.leak_jitter);
  return period * std::max(0.05, jitter(rng_));  // never a step back, never a burst
}

void NoiseInjector::start(std::int64_t t0) {
  started_ = true;
  const auto origin = static_cast<double>(t0);
  next_shot_ = shot_total_hz_ > 0 ? origin + next_gap_us(shot_total_hz_) : kNever;
  const double hot_total = spec_.hot_rate_hz * static_cast<double>(hot_.size());
  next_hot_ = hot_total > 0 ? origin + next_gap_us(hot_total) : kNever;
  if (spec_.leak_rate_hz > 0) {
    std::uniform_real_distribution<double> phase(0.0, 1e6 / spec_.leak_rate_hz);
    std::vector<Pending> first(shot_rate_.size());
    for (std::uint32_t p = 0; p < first.size(); ++p) first[p] = {origin + phase(rng_), p};
    leaks_ = decltype(leaks_)(std::greater<>{}, std::move(first));
  }
}

bool NoiseInjector::next_before(double until, Event& e) {
  const double leak_t = leaks_.empty() ? kNever : leaks_.top().t_us;
  const double t = std::min({next_shot_, next_hot_, leak_t});
  if (!(t < until)) return false;
  std::uint32_t pixel;
  if (t == next_shot_) {
    pixel = shot_pixel_(rng_);
    e.p = static_cast<std::uint8_t>(std::bernoulli_distribution(0.5)(rng_));
    ++(e.p ? counts_.shot_on : counts_.shot_off);
    next_shot_ += next_gap_us(shot_total_hz_);
  } else if (t == next_hot_) {
    pixel = hot_[std::uniform_int_distribution<std::size_t>(0, hot_.size() - 1)(rng_)];
    e.p = static_cast<std::uint8_t>(std::bernoulli_distribution(0.5)(rng_));
    ++counts_.hot;
    next_hot_ += next_gap_us(spec_.hot_rate_hz * static_cast<double>(hot_.size()));
  } else {
    Pending leak = leaks_.top();
    leaks_.pop();
    pixel = leak.pixel;
    e.p = 1;  // leak events are ON: the photoreceptor's junction leakage raises the signal
    ++counts_.leak;
    leak.t_us += next_leak_period_us();
    leaks_.push(leak);
  }
  e.t = static_cast<std::int64_t>(std::floor(t));
  e.x = static_cast<std::int16_t>(pixel % static_cast<std::uint32_t>(geometry_.width));
  e.y = static_cast<std::int16_t>(pixel / static_cast<std::uint32_t>(geometry_.width));
  return true;
}

void NoiseInjector::inject(const EventChunk& in, EventChunk& out) {
  out.clear();
  if (in.empty()) return;
  if (!started_) start(in.events.front().t);
  out.events.reserve(in.size() * 2);
  out.labels.reserve(in.size() * 2);
  Event noise;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const Event& e = in.events[i];
    // Noise strictly before this microsecond comes first; noise within it, after the event.
    while (next_before(static_cast<double>(e.t), noise)) {
      out.events.push_back(noise);
      out.labels.push_back(kNoise);
    }
    out.events.push_back(e);
    out.labels.push_back(in.has_labels() ? in.labels[i] : static_cast<std::uint8_t>(kReal));
    ++counts_.recorded;
  }
}

}  // namespace evd
