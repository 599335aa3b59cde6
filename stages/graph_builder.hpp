// Turns each event and its neighbours into the model's graph input (node features relative to
// the volume), packed into a GraphBatch.
#pragma once

#include <vector>

#include "model/graph_batch.hpp"
#include "stages/neighbourhood_index.hpp"

namespace evd {

// Adds event `e` (node 0) and `neighbours` (latest first) as the next graph of `batch`.
void append_graph(GraphBatch& batch, const Event& e, const std::vector<Neighbour>& neighbours, const Window& window);

}  // namespace evd
