#include "stages/dvs_simulator.hpp"

#include "stages/pixel_poisson.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>

namespace evd {

namespace {

constexpr double kSliceUs = 10'000;
// Dark current, in lux-equivalents: it dominates the photocurrent of dark pixels in dim light,
// which compresses their log-contrast, so that moonlight gives few signal events.
constexpr double kDarkLux = 0.3;
// v2e: the shot-noise rate of the brightest pixels is this fraction of the darkest pixels'.
constexpr double kShotBrightFactor = 0.25;
constexpr double kLeakJitter = 0.1;  // v2e's leak_jitter_fraction

}  // namespace

const std::vector<LightLevel>& light_table() {
  // Our choice of values, within the ranges the literature reports for DAVIS346-class sensors:
  // background activity of ~0.1 Hz/pixel in good light rising to several Hz/pixel in low light
  // (Guo & Delbruck 2022), photoreceptor bandwidth of hundreds of Hz in daylight falling to a
  // few Hz near moonlight (Lichtsteiner et al. 2008; v2e's intensity-dependent cutoff), and
  // timestamp jitter from tens of microseconds to milliseconds as light falls.
  static const std::vector<LightLevel> table{
      {0.15, 8.0, 0.5, 8, 2000},
      {5, 2.0, 0.3, 40, 500},
      {300, 0.3, 0.15, 200, 100},
      {750, 0.1, 0.1, 300, 50},
  };
  return table;
}

LightLevel light_level(double lux) {
  if (!std::isfinite(lux) || lux < 0.1 || lux > 1000)
    throw std::invalid_argument("light level " + std::to_string(lux) + " lux: the simulator knows 0.1 to 1000 lux");
  const auto& t = light_table();
  if (lux <= t.front().lux) return {lux, t.front().shot_rate_hz, t.front().leak_rate_hz, t.front().cutoff_hz, t.front().jitter_us};
  if (lux >= t.back().lux) return {lux, t.back().shot_rate_hz, t.back().leak_rate_hz, t.back().cutoff_hz, t.back().jitter_us};
  std::size_t i = 1;
  while (t[i].lux < lux) ++i;
  const double f = (std::log(lux) - std::log(t[i - 1].lux)) / (std::log(t[i].lux) - std::log(t[i - 1].lux));
  const auto mix = [&](double a, double b) { return std::exp(std::log(a) + f * (std::log(b) - std::log(a))); };
  return {lux, mix(t[i - 1].shot_rate_hz, t[i].shot_rate_hz), mix(t[i - 1].leak_rate_hz, t[i].leak_rate_hz),
          mix(t[i - 1].cutoff_hz, t[i].cutoff_hz), mix(t[i - 1].jitter_us, t[i].jitter_us)};
}

Texture procedural_texture(int width, int height, std::uint64_t seed, double clutter) {
  Texture tex{width, height, std::vector<float>(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.45f)};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  if (!(clutter > 0) || clutter > 100) throw std::invalid_argument("simulator: clutter must be in (0, 100], not " + std::to_string(clutter));
  const int shapes = clutter == 1.0 ? std::max(8, width * height / 2500) : std::max(1, static_cast<int>(std::lround(clutter * std::max(8, width * height / 2500))));
  for (int s = 0; s < shapes; ++s) {
    const double cx = u(rng) * width, cy = u(rng) * height;
    const double size = 6 + u(rng) * std::min(width, height) / 6.0;
    const auto value = static_cast<float>(0.05 + 0.95 * u(rng));
    const bool disk = u(rng) < 0.5;
    for (int y = std::max(0, static_cast<int>(cy - size)); y < std::min(height, static_cast<int>(cy + size) + 1); ++y)
      for (int x = std::max(0, static_cast<int>(cx - size)); x < std::min(width, static_cast<int>(cx + size) + 1); ++x) {
        const double dx = x - cx, dy = y - cy;
        if (disk ? dx * dx + dy * dy <= size * size : (std::abs(dx) <= size && std::abs(dy) <= size * 0.6))
          tex.reflectance[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)] = value;
      }
  }
  return tex;
}

Texture texture_from_frame(const ApsFrame& frame) {
  // A 3x3 mean first: the frame's own read noise would otherwise move with the scene and fire
  // "signal" events in every dark region.
  Texture tex{frame.width, frame.height, std::vector<float>(frame.pixels.size())};
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      float sum = 0;
      int n = 0;
      for (int v = std::max(0, y - 1); v <= std::min(frame.height - 1, y + 1); ++v)
        for (int u = std::max(0, x - 1); u <= std::min(frame.width - 1, x + 1); ++u, ++n)
          sum += frame.pixels[static_cast<std::size_t>(v) * static_cast<std::size_t>(frame.width) + static_cast<std::size_t>(u)];
      tex.reflectance[static_cast<std::size_t>(y) * static_cast<std::size_t>(frame.width) + static_cast<std::size_t>(x)] =
          std::max(0.02f, sum / static_cast<float>(n) / 255.f);
    }
  return tex;
}

DvsSimulator::DvsSimulator(const SimulatorConfig& config, Texture texture)
    : config_(config), texture_(std::move(texture)), light_(light_level(config.lux)), rng_(config.seed) {
  const Geometry& g = config.geometry;
  if (!g.known()) throw std::invalid_argument("simulator: the sensor geometry is unknown");
  if (!(config.duration_s > 0) || !(config.speed_px_per_s >= 0) || !(config.square_side_px >= 0) || !(config.step_us > 0) ||
      !(config.frame_rate_hz >= 0) || !(config.threshold > 0) || !(config.threshold_sigma >= 0) || !(config.refractory_us >= 0))
    throw std::invalid_argument("simulator: duration, step and threshold must be positive; speed, side, frame rate, mismatch and refractory period not negative");
  const int need_w = g.width + static_cast<int>(std::ceil(config.square_side_px)) + 2;
  const int need_h = g.height + static_cast<int>(std::ceil(config.square_side_px)) + 2;
  if (texture_.width == 0) texture_ = procedural_texture(need_w, need_h, config.seed ^ 0x5eedULL, config.clutter);
  if (texture_.width < need_w || texture_.height < need_h)
    throw std::invalid_argument("simulator: a texture of " + std::to_string(texture_.width) + "x" + std::to_string(texture_.height) +
                                " does not cover the sensor plus the square (" + std::to_string(need_w) + "x" + std::to_string(need_h) + ")");
  const std::size_t pixels = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
  std::normal_distribution<double> mismatch(config.threshold, config.threshold_sigma);
  on_threshold_.resize(pixels);
  off_threshold_.resize(pixels);
  for (std::size_t p = 0; p < pixels; ++p) {
    on_threshold_[p] = static_cast<float>(std::max(0.01, mismatch(rng_)));
    off_threshold_[p] = static_cast<float>(std::max(0.01, mismatch(rng_)));
  }
  lowpass_.resize(pixels);
  brightness_.resize(pixels);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(g.width) + static_cast<std::size_t>(x);
      brightness_[p] = reflectance(x, y);
      lowpass_[p] = static_cast<float>(std::log(brightness_[p] * config.lux + kDarkLux));
    }
  memory_ = lowpass_;
  last_event_us_.assign(pixels, -1e18);
  next_leak_us_.resize(pixels);
  if (light_.leak_rate_hz > 0) {
    std::uniform_real_distribution<double> phase(0, 1e6 / light_.leak_rate_hz);
    for (double& t : next_leak_us_) t = phase(rng_);
  }
}

void DvsSimulator::offset_at(double t_us, double& ox, double& oy) const {
  ox = oy = 0;
  const double side = config_.square_side_px;
  if (config_.motion == Motion::static_camera || side <= 0) return;
  const double s = std::fmod(config_.speed_px_per_s * t_us * 1e-6, 4 * side);
  if (s < side) ox = s;
  else if (s < 2 * side) ox = side, oy = s - side;
  else if (s < 3 * side) ox = 3 * side - s, oy = side;
  else oy = 4 * side - s;
}

float DvsSimulator::reflectance(double sx, double sy) const {
  const int x0 = static_cast<int>(std::floor(sx)), y0 = static_cast<int>(std::floor(sy));
  const auto fx = static_cast<float>(sx - x0), fy = static_cast<float>(sy - y0);
  const float a = texture_.at(x0, y0), b = texture_.at(x0 + 1, y0), c = texture_.at(x0, y0 + 1), d = texture_.at(x0 + 1, y0 + 1);
  return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy;
}

void DvsSimulator::step(double t0, double t1) {
  const Geometry& g = config_.geometry;
  double ox, oy;
  offset_at(t1, ox, oy);
  const double dt_s = (t1 - t0) * 1e-6;
  const auto lux = static_cast<float>(config_.lux);
  const auto bandwidth = static_cast<float>(2 * std::numbers::pi * light_.cutoff_hz * dt_s);
  std::normal_distribution<double> jitter(0, light_.jitter_us);
  const double clip = 4 * light_.jitter_us;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(g.width) + static_cast<std::size_t>(x);
      const float r = reflectance(x + ox, y + oy);
      brightness_[p] = r;
      // The photoreceptor follows log intensity through a low-pass whose bandwidth grows with
      // the pixel's photocurrent (v2e), so that dim pixels lag.
      const float target = std::log(r * lux + static_cast<float>(kDarkLux));
      const float alpha = std::min(1.f, bandwidth * (0.1f + 0.9f * r));
      lowpass_[p] += alpha * (target - lowpass_[p]);
      const float change = lowpass_[p] - memory_[p];
      const bool on = change > 0;
      const float threshold = on ? on_threshold_[p] : off_threshold_[p];
      const int crossings = static_cast<int>(std::abs(change) / threshold);
      for (int k = 1; k <= crossings; ++k) {
        const double t = t0 + (t1 - t0) * k / crossings;
        if (t - last_event_us_[p] < config_.refractory_us) break;  // the rest waits for the pixel to recover
        last_event_us_[p] = t;
        memory_[p] += on ? threshold : -threshold;
        const double shown = t + std::clamp(jitter(rng_), -clip, clip);
        pending_.push_back(Event{static_cast<std::int64_t>(std::floor(std::max(0.0, shown))), static_cast<std::int16_t>(x),
                                 static_cast<std::int16_t>(y), static_cast<std::uint8_t>(on)});
        pending_labels_.push_back(kReal);
      }
    }
}

void DvsSimulator::noise(double t0, double t1) {
  const Geometry& g = config_.geometry;
  // Shot noise: one Poisson process over the sensor, each event on a pixel drawn by its rate
  // (dark pixels four times the bright ones', v2e), ON and OFF alike likely.
  std::vector<double> rate(brightness_.size());
  for (std::size_t p = 0; p < rate.size(); ++p) rate[p] = light_.shot_rate_hz * ((kShotBrightFactor - 1) * brightness_[p] + 1);
  PixelPoisson(rate).append_window(t0, t1, g.width, rng_, [&](const Event& e) {
    pending_.push_back(e);
    pending_labels_.push_back(kNoise);
  });
  // Leak events: periodic ON events per pixel, the period jittered (v2e's leak model).
  if (light_.leak_rate_hz > 0) {
    std::normal_distribution<double> period(1e6 / light_.leak_rate_hz, kLeakJitter * 1e6 / light_.leak_rate_hz);
    for (std::size_t p = 0; p < next_leak_us_.size(); ++p)
      while (next_leak_us_[p] < t1) {
        pending_.push_back(Event{static_cast<std::int64_t>(std::floor(next_leak_us_[p])), static_cast<std::int16_t>(p % static_cast<std::size_t>(g.width)),
                                 static_cast<std::int16_t>(p / static_cast<std::size_t>(g.width)), 1});
        pending_labels_.push_back(kNoise);
        next_leak_us_[p] += std::max(0.05e6 / light_.leak_rate_hz, period(rng_));
      }
  }
}

ApsFrame DvsSimulator::frame_at(double t_us) const {
  // Exposure scales with light up to 300 lux; dim frames are dark and grainy.
  const Geometry& g = config_.geometry;
  ApsFrame f;
  f.t = f.exposure_start = f.exposure_end = static_cast<std::int64_t>(t_us);
  f.width = g.width;
  f.height = g.height;
  f.pixels.resize(static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height));
  const double gain = std::min(1.0, std::sqrt(config_.lux / 300.0));
  std::mt19937_64 grain(config_.seed ^ static_cast<std::uint64_t>(t_us));
  std::normal_distribution<double> read_noise(0, 1 + 6 * (1 - gain));
  double ox, oy;
  offset_at(t_us, ox, oy);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      f.pixels[static_cast<std::size_t>(y) * static_cast<std::size_t>(g.width) + static_cast<std::size_t>(x)] =
          static_cast<std::uint8_t>(std::clamp(255.0 * gain * reflectance(x + ox, y + oy) + read_noise(grain), 0.0, 255.0));
  return f;
}

bool DvsSimulator::next(EventChunk& events, std::vector<ApsFrame>& frames) {
  events.clear();
  const double end = config_.duration_s * 1e6;
  if (now_us_ >= end && pending_.empty()) return false;
  const double slice_start = now_us_, slice_end = std::min(end, now_us_ + kSliceUs);
  while (now_us_ < slice_end) {
    if (config_.frame_rate_hz > 0 && next_frame_us_ <= now_us_) {
      frames.push_back(frame_at(now_us_));
      next_frame_us_ += 1e6 / config_.frame_rate_hz;
    }
    const double t1 = std::min(slice_end, now_us_ + config_.step_us);
    step(now_us_, t1);
    now_us_ = t1;
  }
  if (slice_end > slice_start) noise(slice_start, slice_end);
  // Jitter can move a signal event up to 4 sigma: only what is older than that is final.
  const double safe = now_us_ >= end ? 1e300 : now_us_ - 4 * light_.jitter_us - config_.step_us;
  std::vector<std::size_t> order(pending_.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return pending_[a].t < pending_[b].t; });
  std::vector<Event> rest;
  std::vector<std::uint8_t> rest_labels;
  for (const std::size_t i : order) {
    if (static_cast<double>(pending_[i].t) < safe) {
      events.events.push_back(pending_[i]);
      events.labels.push_back(pending_labels_[i]);
    } else {
      rest.push_back(pending_[i]);
      rest_labels.push_back(pending_labels_[i]);
    }
  }
  pending_ = std::move(rest);
  pending_labels_ = std::move(rest_labels);
  return true;
}

}  // namespace evd
