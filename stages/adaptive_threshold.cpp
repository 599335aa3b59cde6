#include "stages/adaptive_threshold.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace evd {

AdaptiveThreshold::AdaptiveThreshold(const OperatingPointParams& params, float fixed_logit)
    : params_(params), fixed_logit_(fixed_logit), cut_(fixed_logit) {
  if (params.probe_every < 1 || params.horizon_us < 1 || params.update_every < 1)
    throw std::invalid_argument("operating point: probe_every, horizon and update_every must be positive");
  if (!(params.shift_cost >= 0) || !(params.max_shift >= 0))
    throw std::invalid_argument("operating point: shift_cost and max_shift must not be negative");
}

int AdaptiveThreshold::bin_of(float logit) {
  const float x = (std::clamp(logit, -kLogitRange, kLogitRange) + kLogitRange) * (kBins / (2 * kLogitRange));
  return std::min(kBins - 1, static_cast<int>(x));
}

bool AdaptiveThreshold::decide(float logit, std::int64_t t) {
  if (!started_) {
    last_update_t_ = t;
    started_ = true;
  }
  const bool keep = logit >= cut_;
  events_[static_cast<std::size_t>(bin_of(logit))] += 1.0;
  if (++since_update_ >= params_.update_every) update(t);
  return keep;
}

void AdaptiveThreshold::probe(float logit, double weight_us) {
  probes_[static_cast<std::size_t>(bin_of(logit))] += weight_us;
  ++probes_seen_;
}

void AdaptiveThreshold::update(std::int64_t t) {
  since_update_ = 0;
  const double decay = std::exp(-static_cast<double>(t - last_update_t_) / static_cast<double>(params_.horizon_us));
  last_update_t_ = t;
  double events_total = 0, probes_total = 0;
  for (int b = 0; b < kBins; ++b) {
    events_[static_cast<std::size_t>(b)] *= decay;
    probes_[static_cast<std::size_t>(b)] *= decay;
    events_total += events_[static_cast<std::size_t>(b)];
    probes_total += probes_[static_cast<std::size_t>(b)];
  }
  if (probes_seen_ < params_.min_probes || !(events_total > 0) || !(probes_total > 0)) return;
  // The cut at the lower edge of bin b removes bins below b: the share of noise removed, minus
  // the share of all events removed, is what the balanced accuracy grows with; less what the
  // move from the model's own threshold costs.
  constexpr float width = 2 * kLogitRange / kBins;
  const auto edge = [](int b) { return -kLogitRange + static_cast<float>(b) * width; };
  double below_probes = 0, below_events = 0, best = -std::numeric_limits<double>::infinity();
  int best_bin = -1;
  for (int b = 0; b <= kBins; ++b) {
    if (b > 0) {
      below_probes += probes_[static_cast<std::size_t>(b - 1)];
      below_events += events_[static_cast<std::size_t>(b - 1)];
    }
    const float shift = std::abs(edge(b) - fixed_logit_);
    if (shift > params_.max_shift) continue;
    const double gain = below_probes / probes_total - below_events / events_total - params_.shift_cost * shift;
    if (gain > best) best = gain, best_bin = b;
  }
  // A bound narrower than a bin leaves no edge within it: the model's threshold stays.
  // Bin b starts at -range + b * width; a cut of kBins removes everything but the clamped top.
  cut_ = best_bin < 0 ? fixed_logit_ : edge(best_bin);
}

}  // namespace evd
