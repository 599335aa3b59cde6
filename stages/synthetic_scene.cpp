#include "stages/synthetic_scene.hpp"

#include "stages/pixel_poisson.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

namespace evd {

SyntheticScene::SyntheticScene(const SyntheticSceneConfig& config) : config_(config), rng_(config.seed) {
  if (!config.geometry.known()) throw std::invalid_argument("synthetic scene needs a geometry");
  if (config.bar_speed_px_per_s <= 0) throw std::invalid_argument("bar speed must be positive");
  now_us_ = config.start_us;
  end_us_ = config.start_us + static_cast<std::int64_t>(std::llround(config.duration_s * 1e6));
}

bool SyntheticScene::next(EventChunk& out) {
  out.clear();
  if (now_us_ >= end_us_) return false;
  const std::int64_t to = std::min(now_us_ + 1000, end_us_);
  add_edge_crossings(now_us_, to, out);
  add_noise(now_us_, to, out);
  std::vector<std::size_t> order(out.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return out.events[a].t < out.events[b].t; });
  EventChunk sorted;
  sorted.events.reserve(order.size());
  sorted.labels.reserve(order.size());
  for (std::size_t i : order) {
    sorted.events.push_back(out.events[i]);
    sorted.labels.push_back(out.labels[i]);
  }
  out = std::move(sorted);
  now_us_ = to;
  return true;
}

void SyntheticScene::add_edge_crossings(std::int64_t from_us, std::int64_t to_us, EventChunk& out) {
  const int w = config_.geometry.width;
  const int h = config_.geometry.height;
  const double v = config_.bar_speed_px_per_s;
  const auto rel = [&](std::int64_t t) { return static_cast<double>(t - config_.start_us) * 1e-6 * v; };
  std::uniform_int_distribution<int> jitter(0, 300);
  const auto first = static_cast<std::int64_t>(std::ceil(rel(from_us)));
  const auto last = static_cast<std::int64_t>(std::ceil(rel(to_us)));
  for (std::int64_t k = first; k < last; ++k) {
    const std::int64_t t = config_.start_us + static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e6 / v));
    for (int edge = 0; edge < 2; ++edge) {
      const std::int64_t column = k - (edge == 0 ? 0 : config_.bar_width_px);
      if (column < 0) continue;
      const auto x = static_cast<std::int16_t>(column % w);
      for (int y = h / 4; y < 3 * h / 4; ++y) {
        Event e;
        e.t = std::min<std::int64_t>(t + jitter(rng_), to_us - 1);
        e.x = x;
        e.y = static_cast<std::int16_t>(y);
        e.p = edge == 0 ? 1 : 0;
        out.events.push_back(e);
        out.labels.push_back(kReal);
      }
    }
  }
}

void SyntheticScene::add_noise(std::int64_t from_us, std::int64_t to_us, EventChunk& out) {
  const Geometry& g = config_.geometry;
  if (to_us <= from_us) return;
  const auto pixels = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
  PixelPoisson(pixels, config_.shot_noise_hz_per_pixel)
      .append_window(static_cast<double>(from_us), static_cast<double>(to_us), g.width, rng_, [&](const Event& e) {
        out.events.push_back(e);
        out.labels.push_back(kNoise);
      });
}

}  // namespace evd
