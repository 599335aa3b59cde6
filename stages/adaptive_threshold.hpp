// Beyond the paper: a decision threshold that every stream sets for itself, without labels.
//
// A fixed threshold on p(real) carries poorly to a sensor, a scene density or a noise level the
// model never saw. But the scores that noise gets on *this* stream can be measured on it: noise
// events (shot, leak, hot) come at places and times that have nothing to do with the scene, so
// (Poisson arrivals see time averages) a noise event's view of the past is that of a random pixel
// at a random time. The pipeline therefore scores probes, virtual events at random pixels that
// are measured and scored like events but never recorded, one every `probe_every` events. Each
// probe weighs the stream time since the one before it, so that their mixture is uniform in
// time, as noise is.
//
// With F_n the distribution of the probes' scores (noise) and F the events' (a mixture of noise
// and signal), the balanced accuracy of a cut c (keep score >= c) is
// (1 + (F_n(c) - F(c)) / share of signal) / 2: the cut that maximises F_n(c) - F(c) maximises
// the balanced accuracy, whatever the share of signal, which need not be known. Both
// distributions are histograms of the logit that forget with a time constant; the cut is
// recomputed every `update_every` events, in stream order, so that it does not depend on how the
// stream is cut into chunks, batches, shards or threads. Until `min_probes` probes have been seen
// the model's own threshold applies.
//
// The measured gain is only an estimate (the probes stand for noise imperfectly, and on a stream
// that is nearly all noise the gain is nearly flat), so a cut may be asked to pay for every logit
// it moves away from the model's own threshold, and be bounded (OperatingPointParams).
//
// Promises: decide() and probe() must be fed in stream order; the same sequence gives the same
// decisions.
#pragma once

#include <algorithm>
#include <array>
#include <concepts>
#include <cstdint>

#include "model/operating_point.hpp"
#include "stages/probe.hpp"

namespace evd {

class AdaptiveThreshold {
 public:
  static constexpr int kBins = 256;
  static constexpr float kLogitRange = 16.f;  // logits are clamped to +-16; a bin is 1/8 wide

  // `fixed_logit`: the model's own threshold, as a logit, until enough probes have come.
  AdaptiveThreshold(const OperatingPointParams& params, float fixed_logit);

  // The next event of the stream, with the model's logit: whether it is kept; then it counts.
  bool decide(float logit, std::int64_t t) {
    return decide(logit, [t] { return t; });
  }
  // The same, with `time()` giving the event's time: called only when the cut is recomputed, so
  // that a caller reads the events' times (memory another thread wrote) once per update_every.
  template <std::invocable Time>
  bool decide(float logit, Time&& time) {  // inline: it runs once per event, in order
    if (!started_) {
      last_update_t_ = time();
      started_ = true;
    }
    const bool keep = logit >= cut_;
    events_[static_cast<std::size_t>(bin_of(logit))] += 1.0;
    if (++since_update_ >= params_.update_every) update(time());
    return keep;
  }
  // The next probe, standing for `weight_us` of stream time.
  void probe(float logit, double weight_us);
  float cut() const { return cut_; }  // the current threshold, as a logit

 private:
  static int bin_of(float logit) {
    const float x = (std::clamp(logit, -kLogitRange, kLogitRange) + kLogitRange) * (kBins / (2 * kLogitRange));
    return std::min(kBins - 1, static_cast<int>(x));
  }
  static float edge(int bin);  // the lower edge of a bin, as a logit
  static constexpr std::size_t kPaddedEdges = kBins + 8;  // the kBins + 1 edges, padded to whole vectors
  // The stream's share of noise, from the weights below each edge (OperatingPointParams).
  static double noise_share(const std::array<double, kPaddedEdges>& below_events, double events_total,
                            const std::array<double, kPaddedEdges>& below_probes, double probes_total);
  void update(std::int64_t t);

  OperatingPointParams params_;
  float fixed_logit_;
  float cut_;
  std::array<double, kBins> events_{}, probes_{};
  std::array<double, kPaddedEdges> shift_cost_{};  // per edge: what a cut there pays
  int first_allowed_ = 0, last_allowed_ = -1;   // the edges a cut may take (none when last < first)
  std::uint64_t probes_seen_ = 0;
  std::uint32_t since_update_ = 0;
  std::int64_t last_update_t_ = 0;
  bool started_ = false;
};

}  // namespace evd
