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

NoiseInjector::NoiseInjector(const Geometry& geometry, const NoiseSpec& spec, RecordedNoise recorded)
    : geometry_(geometry), spec_(spec), rng_(spec.seed), recorded_(std::move(recorded)) {
  require(geometry.known(), "the sensor geometry is unknown");
  const auto rate_ok = [](double r) { return std::isfinite(r) && r >= 0; };
  require(rate_ok(spec.shot_rate_hz), "shot rate must be a finite rate >= 0 Hz, not " + std::to_string(spec.shot_rate_hz));
  require(rate_ok(spec.leak_rate_hz), "leak rate must be a finite rate >= 0 Hz, not " + std::to_string(spec.leak_rate_hz));
  require(rate_ok(spec.hot_rate_hz), "hot-pixel rate must be a finite rate >= 0 Hz, not " + std::to_string(spec.hot_rate_hz));
  require(rate_ok(spec.rate_spread_decades), "rate spread must be >= 0 decades, not " + std::to_string(spec.rate_spread_decades));
  require(rate_ok(spec.leak_jitter), "leak jitter must be >= 0, not " + std::to_string(spec.leak_jitter));
  require(rate_ok(spec.hot_rate_max_hz) && (spec.hot_rate_max_hz == 0 || spec.hot_rate_max_hz >= spec.hot_rate_hz),
          "the highest hot-pixel rate must be 0 (all at the hot rate) or at least the hot rate, not " + std::to_string(spec.hot_rate_max_hz));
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
  if (spec.shot_rate_hz > 0) shot_ = PixelPoisson(shot_rate_);

  std::vector<std::uint32_t> all(pixels);
  std::iota(all.begin(), all.end(), 0u);
  for (int i = 0; i < spec.hot_pixels; ++i) {
    std::uniform_int_distribution<std::size_t> pick(static_cast<std::size_t>(i), pixels - 1);
    std::swap(all[static_cast<std::size_t>(i)], all[pick(rng_)]);
  }
  hot_.assign(all.begin(), all.begin() + spec.hot_pixels);
  hot_process_ = PixelPoisson(hot_.size(), spec.hot_rate_hz);
  // Draws beyond the plain spec come after all of its own, so that a plain spec's noise is the
  // same as before these options existed.
  if (spec.hot_rate_max_hz > spec.hot_rate_hz && !hot_.empty()) {
    std::uniform_real_distribution<double> log_rate(std::log(spec.hot_rate_hz), std::log(spec.hot_rate_max_hz));
    for (std::size_t i = 0; i < hot_.size(); ++i) hot_rate_.push_back(std::exp(log_rate(rng_)));
    hot_process_ = PixelPoisson(hot_rate_);
  }
  if (spec.hot_fixed_polarity)
    for (std::size_t i = 0; i < hot_.size(); ++i) hot_polarity_.push_back(static_cast<std::int8_t>(std::bernoulli_distribution(0.5)(rng_)));

  if (recorded_.events.empty() && !recorded_.geometry.known()) return;
  const Geometry& g = recorded_.geometry;
  require(g.known(), "recorded noise needs its sensor geometry");
  require(!recorded_.events.empty(), "the recorded noise holds no events");
  require(recorded_.keep > 0 && recorded_.keep <= 1, "the kept fraction of the recorded noise must be in (0, 1], not " + std::to_string(recorded_.keep));
  for (std::size_t i = 0; i < recorded_.events.size(); ++i) {
    const Event& e = recorded_.events[i];
    require(g.contains(e.x, e.y), "recorded noise event " + std::to_string(i) + " at (" + std::to_string(e.x) + ", " + std::to_string(e.y) +
                                      ") is outside its " + g.to_string() + " sensor");
    require(i == 0 || e.t >= recorded_.events[i - 1].t, "recorded noise event " + std::to_string(i) + " steps back in time");
  }
  recorded_span_us_ = static_cast<double>(recorded_.events.back().t - recorded_.events.front().t) + 1.0;
  std::uniform_real_distribution<double> shift(0.0, recorded_span_us_);
  for (int dy = 0; dy < geometry.height; dy += g.height)
    for (int dx = 0; dx < geometry.width; dx += g.width) {
      // A tile whose events all fall outside the sensor (a crop) would be skipped for ever.
      const bool lands = std::any_of(recorded_.events.begin(), recorded_.events.end(), [&](const Event& e) { return geometry.contains(e.x + dx, e.y + dy); });
      const double s = shift(rng_);
      if (lands) tiles_.push_back({dx, dy, s});
    }
}

double NoiseInjector::cursor_time(const Cursor& c) const {
  const double rel = static_cast<double>(recorded_.events[c.event].t - recorded_.events.front().t);
  return origin_us_ + static_cast<double>(c.loop) * recorded_span_us_ + rel - tiles_[c.tile].shift_us;
}

double NoiseInjector::next_leak_period_us() {
  const double period = 1e6 / spec_.leak_rate_hz;
  std::normal_distribution<double> jitter(1.0, spec_.leak_jitter);
  return period * std::max(0.05, jitter(rng_));  // never a step back, never a burst
}

void NoiseInjector::start(std::int64_t t0) {
  started_ = true;
  const auto origin = static_cast<double>(t0);
  next_shot_ = shot_.silent() ? kNever : origin + shot_.gap_us(rng_);
  next_hot_ = hot_process_.silent() ? kNever : origin + hot_process_.gap_us(rng_);
  if (spec_.leak_rate_hz > 0) {
    std::uniform_real_distribution<double> phase(0.0, 1e6 / spec_.leak_rate_hz);
    std::vector<Pending> first(shot_rate_.size());
    for (std::uint32_t p = 0; p < first.size(); ++p) first[p] = {origin + phase(rng_), p};
    leaks_ = decltype(leaks_)(std::greater<>{}, std::move(first));
  }
  origin_us_ = origin;
  for (std::size_t k = 0; k < tiles_.size(); ++k) {
    const auto& ev = recorded_.events;
    const auto start = std::lower_bound(ev.begin(), ev.end(), tiles_[k].shift_us,
                                        [&](const Event& e, double s) { return static_cast<double>(e.t - ev.front().t) < s; });
    Cursor c{0, k, static_cast<std::size_t>(start - ev.begin()), 0};
    if (c.event == ev.size()) c.event = 0, c.loop = 1;
    c.t_us = cursor_time(c);
    cursors_.push(c);
  }
}

bool NoiseInjector::next_before(double until, Event& e) {
  for (;;) {
    const double leak_t = leaks_.empty() ? kNever : leaks_.top().t_us;
    const double recorded_t = cursors_.empty() ? kNever : cursors_.top().t_us;
    const double t = std::min({next_shot_, next_hot_, leak_t, recorded_t});
    if (!(t < until)) return false;
    std::uint32_t pixel;
    if (t == next_shot_) {
      pixel = static_cast<std::uint32_t>(shot_.pixel(rng_));
      e.p = static_cast<std::uint8_t>(std::bernoulli_distribution(0.5)(rng_));
      ++(e.p ? counts_.shot_on : counts_.shot_off);
      next_shot_ += shot_.gap_us(rng_);
    } else if (t == next_hot_) {
      const std::size_t i = hot_process_.pixel(rng_);
      pixel = hot_[i];
      e.p = hot_polarity_.empty() ? static_cast<std::uint8_t>(std::bernoulli_distribution(0.5)(rng_)) : static_cast<std::uint8_t>(hot_polarity_[i]);
      ++counts_.hot;
      next_hot_ += hot_process_.gap_us(rng_);
    } else if (t == leak_t) {
      Pending leak = leaks_.top();
      leaks_.pop();
      pixel = leak.pixel;
      e.p = 1;  // leak events are ON: the photoreceptor's junction leakage raises the signal
      ++counts_.leak;
      leak.t_us += next_leak_period_us();
      leaks_.push(leak);
    } else {
      Cursor c = cursors_.top();
      cursors_.pop();
      const Event& r = recorded_.events[c.event];
      const Tile& tile = tiles_[c.tile];
      const int x = r.x + tile.dx, y = r.y + tile.dy;
      const std::uint8_t p = r.p;
      if (++c.event == recorded_.events.size()) c.event = 0, ++c.loop;
      c.t_us = cursor_time(c);
      cursors_.push(c);
      if (!geometry_.contains(x, y)) continue;  // cropped
      if (recorded_.keep < 1 && !std::bernoulli_distribution(recorded_.keep)(rng_)) continue;
      pixel = static_cast<std::uint32_t>(y) * static_cast<std::uint32_t>(geometry_.width) + static_cast<std::uint32_t>(x);
      e.p = p;
      ++counts_.transplanted;
    }
    e.t = static_cast<std::int64_t>(std::floor(t));
    e.x = static_cast<std::int16_t>(pixel % static_cast<std::uint32_t>(geometry_.width));
    e.y = static_cast<std::int16_t>(pixel / static_cast<std::uint32_t>(geometry_.width));
    return true;
  }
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
    out.labels.push_back(in.has_labels() && !spec_.ignore_input_labels ? in.labels[i] : static_cast<std::uint8_t>(kReal));
    ++counts_.recorded;
  }
}

}  // namespace evd
