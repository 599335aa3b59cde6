// Probes: virtual events the pipeline measures and scores like events but never records, so that
// it knows what scores noise gets on this very stream (stages/adaptive_threshold.hpp).
#pragma once

#include <cstdint>

#include <evdenoise/event.hpp>

namespace evd {

struct Probe {
  Event at;                // where, when and with which polarity
  std::uint32_t before;    // measured just before events[before] of its chunk
  float weight_us;         // the stream time since the probe before it
};

// Where the probe before the valid event at stream position `position` goes, at time t: a pixel
// and a polarity drawn from the position alone, so that any cut of the stream places it alike.
Event probe_at(std::uint64_t position, std::int64_t t, const Geometry& geometry);

}  // namespace evd
