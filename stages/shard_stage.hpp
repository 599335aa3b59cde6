// One shard of the sharded spatiotemporal index, with the graph builder: the sensor is cut into
// vertical tiles of `tile_width` columns, tile i owned by shard i % shard_count. A shard sees
// every chunk in stream order; for each event it owns it queries its index and builds the
// event's graph; it inserts every event it owns or that lies within L columns of a tile it owns
// (the halo copies), so that it answers its own queries alone. Its index keeps state only for
// the columns it owns.
#pragma once

#include "stages/graph_builder.hpp"
#include "stages/neighbourhood_index.hpp"
#include "stages/recycling_pool.hpp"
#include "stages/work_chunk.hpp"

namespace evd {

struct ShardLayout {
  int shard_count = 1;
  int tile_width = 32;
  int owner(int x) const { return (x / tile_width) % shard_count; }
};

class ShardStage {
 public:
  ShardStage(const Geometry& geometry, const Window& window, ShardLayout layout, int shard, std::size_t batch_size);
  // Builds the graphs of the events of `chunk` this shard owns; must see chunks in order.
  ShardBatchesPtr process(const WorkChunkPtr& chunk);

 private:
  Geometry geometry_;
  Window window_;
  ShardLayout layout_;
  int shard_;
  std::size_t batch_size_;
  enum : std::uint8_t { kNone, kHalo, kOwner };
  std::vector<std::uint8_t> role_;  // per column: what this shard does with its events
  std::vector<std::uint32_t> selected_;
  NeighbourhoodIndex index_;
  GraphBuilder builder_;
  std::vector<Neighbour> scratch_;
  std::shared_ptr<RecyclingPool<ShardBatches>> pool_ = RecyclingPool<ShardBatches>::make();
};

}  // namespace evd
