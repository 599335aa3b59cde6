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
  // The edges within max_shift of the model's threshold (an interval, as the edges ascend) and
  // what moving to each costs: fixed for the stream.
  for (int b = 0; b <= kBins; ++b) {
    const float shift = std::abs(edge(b) - fixed_logit_);
    shift_cost_[static_cast<std::size_t>(b)] = params_.shift_cost * shift;
    if (shift > params_.max_shift) continue;
    if (first_allowed_ > last_allowed_) first_allowed_ = b;
    last_allowed_ = b;
  }
}

float AdaptiveThreshold::edge(int b) { return -kLogitRange + static_cast<float>(b) * (2 * kLogitRange / kBins); }

void AdaptiveThreshold::probe(float logit, double weight_us) {
  probes_[static_cast<std::size_t>(bin_of(logit))] += weight_us;
  ++probes_seen_;
}

void AdaptiveThreshold::update(std::int64_t t) {
  since_update_ = 0;
  const double decay = std::exp(-static_cast<double>(t - last_update_t_) / static_cast<double>(params_.horizon_us));
  last_update_t_ = t;
  // below_*[b]: the weight in the bins below b, summed in bin order (so the last is the total).
  std::array<double, kBins + 1> below_events, below_probes;
  below_events[0] = below_probes[0] = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    events_[b] *= decay;
    probes_[b] *= decay;
    below_events[b + 1] = below_events[b] + events_[b];
    below_probes[b + 1] = below_probes[b] + probes_[b];
  }
  const double events_total = below_events[kBins], probes_total = below_probes[kBins];
  if (probes_seen_ < params_.min_probes || !(events_total > 0) || !(probes_total > 0)) return;
  // The cut at the lower edge of bin b removes bins below b: the share of noise removed, minus
  // the share of all events removed, is what the balanced accuracy grows with; less what the
  // move from the model's own threshold costs. The gains first, with no dependence between bins
  // (their divisions overlap; GCC 12 at -O2 does not vectorise the loop), then the first best.
  std::array<double, kBins + 1> gain;
  for (std::size_t b = 0; b <= kBins; ++b) gain[b] = below_probes[b] / probes_total - below_events[b] / events_total - shift_cost_[b];
  int best_bin = -1;
  double best = -std::numeric_limits<double>::infinity();
  for (int b = first_allowed_; b <= last_allowed_; ++b)
    if (gain[static_cast<std::size_t>(b)] > best) best = gain[static_cast<std::size_t>(b)], best_bin = b;
  // A bound narrower than a bin leaves no edge within it: the model's threshold stays.
  // Bin b starts at -range + b * width; a cut of kBins removes everything but the clamped top.
  cut_ = best_bin < 0 ? fixed_logit_ : edge(best_bin);
}

}  // namespace evd
