// Turns each event and its neighbours into the model's graph input (node features relative to
// the volume), packed into a GraphBatch; the same features as GraphBatch::set_node, bit for bit.
#pragma once

#include <array>
#include <vector>

#include "model/graph_batch.hpp"
#include "stages/neighbourhood_index.hpp"

namespace evd {

class GraphBuilder {
 public:
  explicit GraphBuilder(const Window& window);
  // Adds event `e` (node 0) and `neighbours` (latest first) as the next graph of `batch`.
  void append(GraphBatch& batch, const Event& e, const std::vector<Neighbour>& neighbours) const;

 private:
  Window window_;
  std::array<float, 15> offset_;  // offset_feature(d, L) at d + L: no division per node
  double age_scale_;
};

}  // namespace evd
