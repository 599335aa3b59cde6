#include "stages/graph_builder.hpp"

namespace evd {

void append_graph(GraphBatch& batch, const Event& e, const std::vector<Neighbour>& neighbours, const Window& window) {
  const std::size_t slot = batch.size++;
  batch.nodes[slot] = static_cast<std::uint8_t>(neighbours.size() + 1);
  batch.set_node(slot, 0, 0, 0, 0, window.L, window.T_us);
  for (std::size_t j = 0; j < neighbours.size(); ++j)
    batch.set_node(slot, static_cast<int>(j + 1), neighbours[j].dx, neighbours[j].dy, e.t - neighbours[j].t, window.L, window.T_us);
}

}  // namespace evd
