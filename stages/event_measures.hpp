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

// Entry i of `m` into lane `slot` of `batch` (which has room for its support windows).
void copy_measures(const EventMeasures& m, std::size_t i, GraphBatch& batch, std::size_t slot);

}  // namespace evd
