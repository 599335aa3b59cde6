#include "stages/stream_measures.hpp"

namespace evd {

StreamMeter::StreamMeter(const Geometry& geometry, const MeasureSpec& spec) : spec_(spec) {
  if (spec.noise_rate || spec.event_rate) rate_ = std::make_unique<NoiseRateEstimator>(geometry, spec.rate);
  if (spec.support.windows() > 0) counts_ = std::make_unique<SupportCounter>(geometry, spec.support);
  if (spec.activity_bin_us > 0) activity_ = std::make_unique<PixelActivity>(geometry, spec.activity_bin_us, spec.activity_floor_us);
}

// Every vector the meter fills, for n entries: the noise rate also when only the event rate is
// read (the estimate writes both; measure() lets go of it after).
void StreamMeter::size_for(EventMeasures& m, std::size_t n) const {
  if (rate_) m.noise_rate.resize(n);
  if (rate_ && spec_.event_rate) m.event_rate.resize(n);
  if (counts_) m.support_counts.resize(n * counts_->windows());
  if (activity_) m.activity_own.resize(n), m.activity_around.resize(n);
}

void StreamMeter::make_room(EventMeasures& out, std::size_t n) const {
  size_for(out, n);
  out.clear();
}

void StreamMeter::measure(std::span<const Event> events, std::span<const Probe> probes, EventMeasures& out, EventMeasures& probes_out) {
  const std::size_t n = events.size(), m = probes.size();
  out.clear();
  probes_out.clear();
  size_for(out, n);
  size_for(probes_out, m);
  if (rate_) {
    rate_->estimate(events, out.noise_rate, out.event_rate);
    // A probe gets the rates the stream had just before the event it precedes.
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t before = probes[j].before;
      probes_out.noise_rate[j] = before > 0 ? out.noise_rate[before - 1] : noise_rate_before_;
      if (spec_.event_rate) probes_out.event_rate[j] = before > 0 ? out.event_rate[before - 1] : event_rate_before_;
    }
    if (n > 0) noise_rate_before_ = out.noise_rate.back();
    if (n > 0 && spec_.event_rate) event_rate_before_ = out.event_rate.back();
    if (!spec_.noise_rate) out.noise_rate.clear(), probes_out.noise_rate.clear();
  }
  if (!counts_ && !activity_) return;
  const std::size_t windows = counts_ ? counts_->windows() : 0;
  // The events between two probes in one call each; each probe just before the event it precedes.
  std::size_t from = 0;
  for (std::size_t j = 0; j <= m; ++j) {
    const std::size_t to = j < m ? probes[j].before : n;
    const auto part = events.subspan(from, to - from);
    // The probe's random pixel is asked of the cache while the events before it are measured.
    if (j < m) {
      if (counts_) counts_->prefetch(probes[j].at);
      if (activity_) activity_->prefetch(probes[j].at);
    }
    if (counts_) counts_->count(part, std::span<std::uint8_t>(out.support_counts).subspan(from * windows, part.size() * windows));
    if (activity_)
      activity_->measure(part, std::span<float>(out.activity_own).subspan(from, part.size()), std::span<float>(out.activity_around).subspan(from, part.size()));
    if (j < m) {
      if (counts_) counts_->count_probe(probes[j].at, std::span<std::uint8_t>(probes_out.support_counts).subspan(j * windows, windows));
      if (activity_) activity_->measure_probe(probes[j].at, probes_out.activity_own[j], probes_out.activity_around[j]);
    }
    from = to;
  }
}

}  // namespace evd
