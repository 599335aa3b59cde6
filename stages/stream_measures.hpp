// The per-event measures a model reads beside its graph (model/measure_spec.hpp), taken over the
// whole sensor in stream order: one meter serves the pipeline (before it splits the sensor into
// shards, so that no thread, shard or batch setting changes them) and the graph sampler, so that
// training and inference see the same values, bit for bit. Probes are measured where they fall,
// just before the event they precede, and change nothing.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "model/measure_spec.hpp"
#include "stages/event_measures.hpp"
#include "stages/noise_rate.hpp"
#include "stages/pixel_activity.hpp"
#include "stages/probe.hpp"
#include "stages/support_counts.hpp"

namespace evd {

class StreamMeter {
 public:
  StreamMeter(const Geometry& geometry, const MeasureSpec& spec);
  // Replaces `out` with the measures of `events` (the stream's next events, in time order) and
  // `probes_out` with those of `probes` (each just before events[before], in order of before).
  void measure(std::span<const Event> events, std::span<const Probe> probes, EventMeasures& out, EventMeasures& probes_out);
  const MeasureSpec& spec() const { return spec_; }
  // Leaves `out` empty with room for the measures of `n` events, each byte written once (so
  // resident): memory a long stream then never has to ask for.
  void make_room(EventMeasures& out, std::size_t n) const;

 private:
  void size_for(EventMeasures& m, std::size_t n) const;

  MeasureSpec spec_;
  std::unique_ptr<NoiseRateEstimator> rate_;
  std::unique_ptr<SupportCounter> counts_;
  std::unique_ptr<PixelActivity> activity_;
  float noise_rate_before_ = 0.f, event_rate_before_ = 0.f;  // after the last event measured
};

}  // namespace evd
