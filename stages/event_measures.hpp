// The per-event measures a model reads beside its graph, as the pipeline and the graph sampler
// carry them (taken by stages/stream_measures.hpp).
#pragma once

#include <cstdint>
#include <vector>

#include "model/graph_batch.hpp"

namespace evd {

// One entry per event (or probe), in the order of the events; vectors of measures not taken stay empty.
struct EventMeasures {
  std::vector<float> noise_rate, event_rate;
  std::vector<std::uint8_t> support_counts;  // event i, window d at [i * windows + d]
  std::vector<float> activity_own, activity_around;
  void clear();
};

// Entry i of `m` into lane `slot` of `batch` (which has room for its support windows). Inline:
// the shards call it once per event and probe.
inline void copy_measures(const EventMeasures& m, std::size_t i, GraphBatch& batch, std::size_t slot) {
  if (!m.noise_rate.empty()) batch.noise_rate[slot] = m.noise_rate[i];
  if (!m.event_rate.empty()) batch.event_rate[slot] = m.event_rate[i];
  if (!m.activity_own.empty()) {
    batch.activity_own[slot] = m.activity_own[i];
    batch.activity_around[slot] = m.activity_around[i];
  }
  const std::size_t windows = batch.support_windows;
  for (std::size_t d = 0; d < windows; ++d) batch.support_counts[d * batch.capacity + slot] = m.support_counts[i * windows + d];
}

}  // namespace evd
