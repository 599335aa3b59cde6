#include "stages/shard_stage.hpp"

#include <algorithm>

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
  role_.assign(owned.size(), kNone);
  for (int x = 0; x < geometry.width; ++x)
    for (int n = std::max(0, x - window.L); n <= std::min(geometry.width - 1, x + window.L); ++n)
      if (owned[static_cast<std::size_t>(n)]) role_[static_cast<std::size_t>(x)] = owned[static_cast<std::size_t>(x)] ? kOwner : kHalo;
}

ShardBatchesPtr ShardStage::process(const WorkChunkPtr& chunk) {
  ShardBatchesPtr out = pool_->take();
  out->chunk = chunk;
  out->used = 0;
  ShardBatches::Batch* batch = nullptr;
  const auto& events = chunk->events;
  // First, without branches on where events fall (they mispredict half the time with two
  // shards), the events this shard sees, marked when it owns them; then those alone.
  constexpr std::uint32_t kOwned = 1u << 31;
  selected_.resize(events.size());
  std::size_t seen = 0, owned = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const std::uint8_t role = chunk->decisions[i].valid ? role_[static_cast<std::size_t>(events[i].x)] : std::uint8_t{kNone};
    selected_[seen] = static_cast<std::uint32_t>(i) | (role == kOwner ? kOwned : 0u);
    seen += role != kNone;
    owned += role == kOwner;
  }
  const auto& probes = chunk->probes;
  for (const auto& p : probes) owned += layout_.owner(p.at.x) == shard_;
  const std::size_t windows = chunk->measures.support_counts.size() / std::max<std::size_t>(1, events.size());
  // The next graph's slot: a new batch when the last is full, sized for this shard's share of the
  // chunk (batch storage is zeroed, and with several shards most of a whole chunk's worth would
  // be zeroed for nothing).
  const auto next_slot = [&]() -> GraphBatch& {
    if (!batch || batch->graphs.size == batch_size_) {
      if (out->used == out->batches.size()) out->batches.emplace_back();
      batch = &out->batches[out->used++];
      batch->index.clear();
      batch->graphs.reset(window_.N_max, std::min(batch_size_, owned), windows);
      owned -= std::min(batch_size_, owned);
    }
    return batch->graphs;
  };
  // A probe is queried where it falls in the stream: after the events before it, never inserted.
  // Its ring is asked of the cache when the probe before it is done (its pixel is random).
  std::size_t next_probe = 0;
  const auto prefetch_probe = [&](std::size_t j) {
    if (j < probes.size() && layout_.owner(probes[j].at.x) == shard_) index_.prefetch_query(probes[j].at);
  };
  prefetch_probe(0);
  const auto probes_before = [&](std::size_t limit) {
    for (; next_probe < probes.size() && probes[next_probe].before <= limit; ++next_probe) {
      prefetch_probe(next_probe + 1);
      const auto& p = probes[next_probe];
      if (layout_.owner(p.at.x) != shard_) continue;
      GraphBatch& g = next_slot();
      index_.query(p.at, scratch_);
      builder_.append(g, p.at, scratch_);
      copy_measures(chunk->probe_measures, next_probe, g, g.size - 1);
      batch->index.push_back(static_cast<std::uint32_t>(next_probe) | ShardBatches::kProbe);
    }
  };
  for (std::size_t k = 0; k < seen; ++k) {
    const std::uint32_t i = selected_[k] & ~kOwned;
    const Event& e = events[i];
    probes_before(i);
    if (selected_[k] & kOwned) {
      GraphBatch& g = next_slot();
      index_.query(e, scratch_);
      builder_.append(g, e, scratch_);
      copy_measures(chunk->measures, i, g, g.size - 1);
      batch->index.push_back(i);
    }
    index_.insert(e);
  }
  probes_before(events.size());
  return out;
}

}  // namespace evd
