#include "stages/noise_rate.hpp"

#include <algorithm>

namespace evd {

NoiseRateEstimator::NoiseRateEstimator(const Geometry& geometry, const NoiseRateParams& params)
    : params_(params), pixels_(static_cast<double>(geometry.width) * static_cast<double>(geometry.height)),
      support_(geometry, NeighbourSupportParams{"noise-rate", 1, params.support_us, 1, false}) {
  if (params.window_us < 1) throw std::invalid_argument("noise rate: the window must be positive");
}

void NoiseRateEstimator::estimate(std::span<const Event> events, std::span<float> rate_hz) {
  supported_.resize(events.size());
  support_.decide(events, supported_);
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Decision& d = supported_[i];
    if (d.valid) {
      const std::int64_t t = events[i].t;
      if (!started_) {
        first_t_ = t;
        started_ = true;
      }
      if (!d.keep) unsupported_.push_back(t);
      while (!unsupported_.empty() && unsupported_.front() <= t - params_.window_us) unsupported_.pop_front();
      const std::int64_t span_us = std::clamp<std::int64_t>(t - first_t_, 1000, params_.window_us);
      last_ = static_cast<float>(static_cast<double>(unsupported_.size()) * 1e6 / (static_cast<double>(span_us) * pixels_));
    }
    rate_hz[i] = last_;
  }
}

}  // namespace evd
