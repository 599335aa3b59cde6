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

// Whether a column within `reach` of x is owned.
bool near_owned(const std::vector<bool>& owned, int x, int reach) {
  const int width = static_cast<int>(owned.size());
  for (int n = std::max(0, x - reach); n <= std::min(width - 1, x + reach); ++n)
    if (owned[static_cast<std::size_t>(n)]) return true;
  return false;
}

constexpr std::uint32_t kOwnedBit = 1u << 31, kIndexedBit = 1u << 30, kPosition = kIndexedBit - 1;

}  // namespace

ShardStage::ShardStage(const Geometry& geometry, const Window& window, ShardLayout layout, int shard, std::size_t batch_size,
                       const MeasureSpec& measures)
    : geometry_(geometry), window_(window), layout_(layout), shard_(shard), batch_size_(batch_size == 0 ? 1 : batch_size),
      index_(geometry, window, owned_columns(geometry, layout, shard)), builder_(window), local_(geometry, measures) {
  const auto owned = owned_columns(geometry, layout, shard);
  role_.assign(owned.size(), 0);
  for (int x = 0; x < geometry.width; ++x) {
    auto& role = role_[static_cast<std::size_t>(x)];
    if (owned[static_cast<std::size_t>(x)]) role |= kOwner;
    if (near_owned(owned, x, window.L)) role |= kIndexed;
    if (local_.any() && near_owned(owned, x, local_.radius())) role |= kMeasured;
  }
}

// The support counts and activity of the shard's own events and probes, from the events it sees.
void ShardStage::measure_locally(const WorkChunk& chunk, std::size_t seen) {
  if (!started_) {
    // The activity's bins count from the stream's first event, wherever it fell.
    const auto first = std::find_if(chunk.decisions.begin(), chunk.decisions.end(), [](const Decision& d) { return d.valid; });
    if (first == chunk.decisions.end()) return;
    local_.start_at(chunk.events[static_cast<std::size_t>(first - chunk.decisions.begin())].t);
    started_ = true;
  }
  local_events_.resize(seen);
  local_wanted_.resize(seen);
  for (std::size_t k = 0; k < seen; ++k) {
    local_events_[k] = chunk.events[selected_[k] & kPosition];
    local_wanted_[k] = (selected_[k] & kOwnedBit) != 0;
  }
  local_probes_.clear();
  std::size_t k = 0;
  for (const Probe& p : chunk.probes) {
    if (layout_.owner(p.at.x) != shard_) continue;
    while (k < seen && (selected_[k] & kPosition) < p.before) ++k;
    local_probes_.push_back({p.at, static_cast<std::uint32_t>(k), p.weight_us});
  }
  local_.measure(local_events_, local_wanted_, local_probes_, local_measures_, local_probe_measures_);
}

ShardBatchesPtr ShardStage::process(const WorkChunkPtr& chunk) {
  auto out = std::make_shared<ShardBatches>();
  out->chunk = chunk;
  ShardBatches::Batch* batch = nullptr;
  const auto& events = chunk->events;
  // First, without branches on where events fall (they mispredict half the time with two
  // shards), the events this shard sees, marked with what it does with them; then those alone.
  selected_.resize(events.size());
  std::size_t seen = 0, owned = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const std::uint8_t role = chunk->decisions[i].valid ? role_[static_cast<std::size_t>(events[i].x)] : std::uint8_t{0};
    selected_[seen] = static_cast<std::uint32_t>(i) | ((role & kOwner) ? kOwnedBit : 0u) | ((role & kIndexed) ? kIndexedBit : 0u);
    seen += role != 0;
    owned += role & kOwner;
  }
  const auto& probes = chunk->probes;
  for (const auto& p : probes) owned += layout_.owner(p.at.x) == shard_;
  if (local_.any()) measure_locally(*chunk, seen);
  const std::size_t windows = local_.support_windows();
  // The next graph's slot: a new batch when the last is full, sized for this shard's share of the
  // chunk (batch storage is zeroed, and with several shards most of a whole chunk's worth would
  // be zeroed for nothing).
  const auto next_slot = [&]() -> GraphBatch& {
    if (!batch || batch->graphs.size == batch_size_) {
      batch = &out->batches.emplace_back();
      batch->graphs.reset(window_.N_max, std::min(batch_size_, owned), windows);
      owned -= std::min(batch_size_, owned);
    }
    return batch->graphs;
  };
  // A probe is queried where it falls in the stream: after the events before it, never inserted.
  std::size_t next_probe = 0, own_probes = 0;
  const auto probes_before = [&](std::size_t limit) {
    for (; next_probe < probes.size() && probes[next_probe].before <= limit; ++next_probe) {
      const auto& p = probes[next_probe];
      if (layout_.owner(p.at.x) != shard_) continue;
      GraphBatch& g = next_slot();
      index_.query(p.at, scratch_);
      builder_.append(g, p.at, scratch_);
      copy_measures(chunk->probe_measures, next_probe, g, g.size - 1);
      if (local_.any()) copy_measures(local_probe_measures_, own_probes, g, g.size - 1);
      ++own_probes;
      batch->index.push_back(static_cast<std::uint32_t>(next_probe) | ShardBatches::kProbe);
    }
  };
  for (std::size_t k = 0; k < seen; ++k) {
    const std::uint32_t i = selected_[k] & kPosition;
    const Event& e = events[i];
    probes_before(i);
    if (selected_[k] & kOwnedBit) {
      GraphBatch& g = next_slot();
      index_.query(e, scratch_);
      builder_.append(g, e, scratch_);
      copy_measures(chunk->measures, i, g, g.size - 1);
      if (local_.any()) copy_measures(local_measures_, k, g, g.size - 1);
      batch->index.push_back(i);
    }
    if (selected_[k] & kIndexedBit) index_.insert(e);
  }
  probes_before(events.size());
  return out;
}

}  // namespace evd
