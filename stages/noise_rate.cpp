#include "stages/noise_rate.hpp"

#include <algorithm>

namespace evd {

NoiseRateEstimator::NoiseRateEstimator(const Geometry& geometry, const NoiseRateParams& params)
    : params_(params), pixels_(static_cast<double>(geometry.width) * static_cast<double>(geometry.height)),
      support_(geometry, NeighbourSupportParams{"noise-rate", 1, params.support_us, 1, false}),
      steady_scale_(1e6 / (static_cast<double>(params.window_us) * pixels_)) {
  if (params.window_us < 1) throw std::invalid_argument("noise rate: the window must be positive");
}

void NoiseRateEstimator::estimate(std::span<const Event> events, std::span<float> rate_hz, std::span<float> event_rate_hz) {
  const bool all_events = !event_rate_hz.empty();
  supported_.resize(events.size());
  support_.decide(events, supported_);
  if (unsupported_.size() < tail_ + events.size()) unsupported_.resize(tail_ + events.size());
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Decision& d = supported_[i];
    if (d.valid) {
      const std::int64_t t = events[i].t;
      if (!started_) {
        first_t_ = t;
        started_ = true;
      }
      unsupported_[tail_] = t;
      tail_ += d.keep ^ 1u;
      while (head_ < tail_ && unsupported_[head_] <= t - params_.window_us) ++head_;
      const auto count = static_cast<double>(tail_ - head_);
      const std::int64_t age_us = t - first_t_;
      const auto per_pixel_hz = [&](double n) {
        return static_cast<float>(age_us >= params_.window_us ? n * steady_scale_
                                                              : n * 1e6 / (static_cast<double>(std::max<std::int64_t>(age_us, 1000)) * pixels_));
      };
      last_ = per_pixel_hz(count);
      if (all_events) {
        all_.push_back(t);
        while (all_[all_head_] <= t - params_.window_us) ++all_head_;
        last_all_ = per_pixel_hz(static_cast<double>(all_.size() - all_head_));
      }
    }
    rate_hz[i] = last_;
    if (all_events) event_rate_hz[i] = last_all_;
  }
  if (all_head_ > 4096 && all_head_ * 2 > all_.size()) {
    all_.erase(all_.begin(), all_.begin() + static_cast<std::ptrdiff_t>(all_head_));
    all_head_ = 0;
  }
  if (head_ > 4096 && head_ * 2 > tail_) {
    std::copy(unsupported_.begin() + static_cast<std::ptrdiff_t>(head_), unsupported_.begin() + static_cast<std::ptrdiff_t>(tail_), unsupported_.begin());
    tail_ -= head_;
    head_ = 0;
  }
}

}  // namespace evd
