// The per-event measures a model reads beside its graph (model/measure_spec.hpp), in two parts
// by what they need to see:
// - StreamRates, the stream's noise and event rates: global, so taken over the whole sensor in
//   stream order (the pipeline's producer, before it splits the stream);
// - LocalMeasures, the support counts and the pixel activity: spatial, so an event's values
//   depend only on the events within radius() pixels of it, and a shard takes them for its own
//   events from its tiles and their halos.
// StreamMeter is both over the whole sensor, as the graph sampler takes them: training and
// inference see the same values, bit for bit, whatever the shard layout. Probes are measured
// where they fall, just before the event they precede, and change nothing.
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

class StreamRates {
 public:
  StreamRates(const Geometry& geometry, const MeasureSpec& spec);
  bool any() const { return rate_ != nullptr; }
  // Fills the rates of `out` and `probes_out` for `events` (the stream's next events, in time
  // order) and `probes` (each just before events[before], in order of before); other fields untouched.
  void measure(std::span<const Event> events, std::span<const Probe> probes, EventMeasures& out, EventMeasures& probes_out);

 private:
  MeasureSpec spec_;
  std::unique_ptr<NoiseRateEstimator> rate_;
  float noise_rate_before_ = 0.f, event_rate_before_ = 0.f;  // after the last event measured
};

class LocalMeasures {
 public:
  LocalMeasures(const Geometry& geometry, const MeasureSpec& spec);
  bool any() const { return counts_ || activity_; }
  // How far an event's values reach: they depend on the events within this many columns (and rows).
  int radius() const;
  std::size_t support_windows() const { return counts_ ? counts_->windows() : 0; }
  // The time of the stream's first event inside the sensor: a meter that sees only part of the
  // stream must be told it before its first measure (the activity's bins count from it).
  void start_at(std::int64_t t);
  // Fills the support counts and activity of `out` and `probes_out` for `events` (in stream
  // order: every event within radius() of those that are `wanted`) and `probes`, as
  // StreamRates::measure does. Events not wanted (an empty span: all are) are recorded, not
  // measured: their values are left 0.
  void measure(std::span<const Event> events, std::span<const std::uint8_t> wanted, std::span<const Probe> probes, EventMeasures& out,
               EventMeasures& probes_out);

 private:
  std::unique_ptr<SupportCounter> counts_;
  std::unique_ptr<PixelActivity> activity_;
};

class StreamMeter {
 public:
  StreamMeter(const Geometry& geometry, const MeasureSpec& spec);
  // Replaces `out` with the measures of `events` (the stream's next events, in time order) and
  // `probes_out` with those of `probes` (each just before events[before], in order of before).
  void measure(std::span<const Event> events, std::span<const Probe> probes, EventMeasures& out, EventMeasures& probes_out);
  const MeasureSpec& spec() const { return spec_; }

 private:
  MeasureSpec spec_;
  StreamRates rates_;
  LocalMeasures local_;
};

}  // namespace evd
