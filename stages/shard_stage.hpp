// One shard of the sharded spatiotemporal index, with the graph builder and the spatial measures:
// the sensor is cut into vertical tiles of `tile_width` columns, tile i owned by shard i %
// shard_count. A shard sees every chunk in stream order; for each event it owns it queries its
// index, takes the event's support counts and pixel activity (stages/stream_measures.hpp) and
// builds the event's graph. It records every event it owns or that lies within reach of a tile it
// owns (the halo copies: L columns for the index, the measures' radius for them), so that it
// answers for its own events alone. The stream's rates come with the chunk, measured before the
// split.
#pragma once

#include "model/measure_spec.hpp"
#include "stages/graph_builder.hpp"
#include "stages/neighbourhood_index.hpp"
#include "stages/stream_measures.hpp"
#include "stages/work_chunk.hpp"

namespace evd {

struct ShardLayout {
  int shard_count = 1;
  int tile_width = 32;
  int owner(int x) const { return (x / tile_width) % shard_count; }
};

class ShardStage {
 public:
  // `measures`: what the model reads beside its graph; only the spatial ones are taken here.
  ShardStage(const Geometry& geometry, const Window& window, ShardLayout layout, int shard, std::size_t batch_size, const MeasureSpec& measures = {});
  // Builds the graphs of the events of `chunk` this shard owns; must see chunks in order.
  ShardBatchesPtr process(const WorkChunkPtr& chunk);

 private:
  void measure_locally(const WorkChunk& chunk, std::size_t seen);

  Geometry geometry_;
  Window window_;
  ShardLayout layout_;
  int shard_;
  std::size_t batch_size_;
  enum : std::uint8_t { kOwner = 1, kIndexed = 2, kMeasured = 4 };
  std::vector<std::uint8_t> role_;  // per column: what this shard does with its events
  std::vector<std::uint32_t> selected_;
  NeighbourhoodIndex index_;
  GraphBuilder builder_;
  std::vector<Neighbour> scratch_;
  LocalMeasures local_;
  bool started_ = false;  // told local_ when the stream began
  // This chunk's events seen by the shard, in order, and its own probes, for the local measures.
  std::vector<Event> local_events_;
  std::vector<std::uint8_t> local_wanted_;
  std::vector<Probe> local_probes_;
  EventMeasures local_measures_, local_probe_measures_;
};

}  // namespace evd
