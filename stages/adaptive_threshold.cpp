#include "stages/adaptive_threshold.hpp"

#include <cstring>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "stages/cloned_per_isa.hpp"

namespace evd {

namespace {

// The gain of a cut at each of `n` edges (a multiple of 8): the share of the probes below it,
// less the share of the events, less what the move costs. Eight lanes at a time, in the widest
// vectors the CPU has: the divisions were most of the recomputation. Each lane computes what the
// scalar expression would, in the same order (no multiplication to fuse), so the cut is the same.
EVD_CLONED_PER_ISA void edge_gains(const double* probes_below, double probes_total, const double* events_below, double events_total, const double* cost,
                                   double* gain, std::size_t n) {
  using Lanes = double __attribute__((vector_size(64)));
  for (std::size_t b = 0; b < n; b += 8) {
    Lanes p, e, c;
    std::memcpy(&p, probes_below + b, sizeof p);
    std::memcpy(&e, events_below + b, sizeof e);
    std::memcpy(&c, cost + b, sizeof c);
    const Lanes g = p / probes_total - e / events_total - c;
    std::memcpy(gain + b, &g, sizeof g);
  }
}

}  // namespace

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

double AdaptiveThreshold::noise_share(const std::array<double, kPaddedEdges>& below_events, double events_total,
                                      const std::array<double, kPaddedEdges>& below_probes, double probes_total) {
  // Below the probes' median lies half the noise and what signal scores as low: the events' share
  // there over one half bounds the noise's share from above, closely where signal scores high.
  std::size_t median = 0;
  while (median < kBins && below_probes[median] < 0.5 * probes_total) ++median;
  const double probes_below = below_probes[median] / probes_total;
  return probes_below > 0 ? std::min(1.0, below_events[median] / events_total / probes_below) : 1.0;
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
  // below_*[b]: the weight in the bins below b, summed in bin order (so that below_*[kBins] is
  // the total); the lanes past it are padding.
  std::array<double, kPaddedEdges> below_events{}, below_probes{};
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
  // move from the model's own threshold costs. The gains first, then the first best.
  std::array<double, kPaddedEdges> gain;
  const double* cost = shift_cost_.data();
  std::array<double, kPaddedEdges> scaled_cost;
  if (params_.shift_cost_by_noise) {
    const double share = std::pow(noise_share(below_events, events_total, below_probes, probes_total), params_.noise_power);
    for (std::size_t b = 0; b < kPaddedEdges; ++b) scaled_cost[b] = shift_cost_[b] * share;
    cost = scaled_cost.data();
  }
  edge_gains(below_probes.data(), probes_total, below_events.data(), events_total, cost, gain.data(), kPaddedEdges);
  int best_bin = -1;
  double best = -std::numeric_limits<double>::infinity();
  for (int b = first_allowed_; b <= last_allowed_; ++b)
    if (gain[static_cast<std::size_t>(b)] > best) best = gain[static_cast<std::size_t>(b)], best_bin = b;
  // A bound narrower than a bin leaves no edge within it: the model's threshold stays.
  // Bin b starts at -range + b * width; a cut of kBins removes everything but the clamped top.
  cut_ = best_bin < 0 ? fixed_logit_ : edge(best_bin);
}

}  // namespace evd
