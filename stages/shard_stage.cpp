#include "stages/shard_stage.hpp"

#include "stages/graph_builder.hpp"

namespace evd {

ShardStage::ShardStage(const Geometry& geometry, const Window& window, ShardLayout layout, int shard, std::size_t batch_size)
    : geometry_(geometry), window_(window), layout_(layout), shard_(shard), batch_size_(batch_size == 0 ? 1 : batch_size),
      index_(geometry, window) {}

bool ShardStage::relevant(int x) const {
  if (layout_.shard_count == 1) return true;
  const int lo = std::max(0, x - window_.L), hi = std::min(geometry_.width - 1, x + window_.L);
  for (int tile = lo / layout_.tile_width; tile <= hi / layout_.tile_width; ++tile)
    if (tile % layout_.shard_count == shard_) return true;
  return false;
}

ShardBatchesPtr ShardStage::process(const WorkChunkPtr& chunk) {
  auto out = std::make_shared<ShardBatches>();
  out->chunk = chunk;
  ShardBatches::Batch* batch = nullptr;
  const auto& events = chunk->events;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!chunk->decisions[i].valid || !relevant(e.x)) continue;
    if (layout_.owner(e.x) == shard_) {
      if (!batch || batch->graphs.size == batch_size_) {
        batch = &out->batches.emplace_back();
        batch->graphs.reset(window_.N_max, std::min(batch_size_, events.size() - i));
      }
      index_.query(e, scratch_);
      append_graph(batch->graphs, e, scratch_, window_);
      batch->index.push_back(static_cast<std::uint32_t>(i));
    }
    index_.insert(e, chunk->first_event + i);
  }
  return out;
}

}  // namespace evd
