#include "stages/graph_builder.hpp"

namespace evd {

GraphBuilder::GraphBuilder(const Window& window) : window_(window), offset_{}, age_scale_(age_scale(window.T_us)) {
  for (int d = -window.L; d <= window.L; ++d) offset_[static_cast<std::size_t>(d + window.L)] = offset_feature(d, window.L);
}

void GraphBuilder::append(GraphBatch& batch, const Event& e, const std::vector<Neighbour>& neighbours) const {
  const std::size_t slot = batch.size++;
  const std::size_t stride = batch.capacity;
  const auto L = static_cast<std::size_t>(window_.L);
  batch.nodes[slot] = static_cast<std::uint8_t>(neighbours.size() + 1);
  batch.fx[slot] = offset_[L];
  batch.fy[slot] = offset_[L];
  batch.ft[slot] = age_feature(0, window_.T_us, age_scale_);
  batch.fp[slot] = static_cast<float>(e.p & 1);
  for (std::size_t j = 0; j < neighbours.size(); ++j) {
    const std::size_t i = (j + 1) * stride + slot;
    batch.fx[i] = offset_[static_cast<std::size_t>(neighbours[j].dx + window_.L)];
    batch.fy[i] = offset_[static_cast<std::size_t>(neighbours[j].dy + window_.L)];
    batch.ft[i] = age_feature(e.t - neighbours[j].t, window_.T_us, age_scale_);
    batch.fp[i] = static_cast<float>(neighbours[j].p);
  }
}

}  // namespace evd
