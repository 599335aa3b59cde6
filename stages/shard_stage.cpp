#include "stages/shard_stage.hpp"

#include "stages/graph_builder.hpp"

namespace evd {

namespace {

std::vector<bool> owned_columns(const Geometry& geometry, ShardLayout layout, int shard) {
  std::vector<bool> owned(static_cast<std::size_t>(geometry.width));
  for (int x = 0; x < geometry.width; ++x) owned[static_cast<std::size_t>(x)] = layout.owner(x) == shard;
  return owned;
}

}  // namespace

ShardStage::ShardStage(const Geometry& geometry, const Window& window, ShardLayout layout, int shard, std::size_t batch_size)
    : geometry_(geometry), window_(window), layout_(layout), shard_(shard), batch_size_(batch_size == 0 ? 1 : batch_size),
      index_(geometry, window, owned_columns(geometry, layout, shard)), builder_(window) {
  const auto owned = owned_columns(geometry, layout, shard);
  owned_.assign(owned.begin(), owned.end());
  relevant_.assign(owned_.size(), 0);
  for (int x = 0; x < geometry.width; ++x)
    for (int n = std::max(0, x - window.L); n <= std::min(geometry.width - 1, x + window.L); ++n)
      if (owned[static_cast<std::size_t>(n)]) relevant_[static_cast<std::size_t>(x)] = 1;
}

ShardBatchesPtr ShardStage::process(const WorkChunkPtr& chunk) {
  auto out = std::make_shared<ShardBatches>();
  out->chunk = chunk;
  ShardBatches::Batch* batch = nullptr;
  const auto& events = chunk->events;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!chunk->decisions[i].valid || !relevant_[static_cast<std::size_t>(e.x)]) continue;
    if (owned_[static_cast<std::size_t>(e.x)]) {
      if (!batch || batch->graphs.size == batch_size_) {
        batch = &out->batches.emplace_back();
        batch->graphs.reset(window_.N_max, std::min(batch_size_, events.size() - i));
      }
      index_.query(e, scratch_);
      builder_.append(batch->graphs, e, scratch_);
      batch->index.push_back(static_cast<std::uint32_t>(i));
    }
    index_.insert(e);
  }
  return out;
}

}  // namespace evd
