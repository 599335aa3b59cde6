// The messages of the denoising dataflow: a chunk of consecutive input events with a slot for
// each one's decision, and the graphs one shard built for its part of a chunk.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <evdenoise/event.hpp>
#include "model/graph_batch.hpp"
#include "stages/probe.hpp"
#include "stages/event_measures.hpp"

namespace evd {

struct WorkChunk {
  std::uint64_t seq = 0;          // chunk number, consecutive from 0: the output's order
  std::uint64_t shard_seq = 0;    // among the chunks the shards see (not those shed), consecutive from 0
  std::uint64_t first_event = 0;  // stream position of events[0]
  std::vector<Event> events;
  std::vector<Decision> decisions;  // filled by the shards' inference, one per event
  // When its events entered the pipeline, for latency: runs of consecutive events that entered
  // together (one push, or what a push sent on after waiting for room). Empty unless recorded.
  struct Entered {
    std::int64_t ns;
    std::uint32_t events;
  };
  std::vector<Entered> entered;
  // Per event, what the model reads beside its graph (stages/stream_measures.hpp); else empty.
  EventMeasures measures;
  // For a model with an adaptive operating point (stages/adaptive_threshold.hpp): probes, with
  // their measures in the events' layout, and their scores once inferred.
  std::vector<Probe> probes;
  EventMeasures probe_measures;
  std::vector<float> probe_scores;
  // Decided before the graph under overload (shed or dropped): it goes straight to the output.
  bool decided_early = false;
  int parts_scored = 0;  // shards whose graphs have been scored (the serial collect node's count)
  // Empty, with every vector's capacity kept, for a chunk that is used again.
  void clear() {
    seq = shard_seq = first_event = 0;
    events.clear();
    decisions.clear();
    entered.clear();
    measures.clear();
    probes.clear();
    probe_measures.clear();
    probe_scores.clear();
    decided_early = false;
    parts_scored = 0;
  }
};
using WorkChunkPtr = std::shared_ptr<WorkChunk>;

// One shard's graphs for one chunk: batches of at most B events, each graph tagged with its
// event's index in the chunk, or with kProbe and its probe's index, and room for their scores.
// The first `used` batches are this chunk's; those after them are kept, with their storage, for
// the next chunk a recycled one carries (stages/recycling_pool.hpp). The last to read a part
// moves its chunk out (the denoiser's collect node), so that a part back in its pool keeps no
// chunk from its own.
struct ShardBatches {
  WorkChunkPtr chunk;
  static constexpr std::uint32_t kProbe = 1u << 31;
  struct Batch {
    GraphBatch graphs;
    std::vector<std::uint32_t> index;
    std::vector<float> scores;
  };
  std::vector<Batch> batches;
  std::size_t used = 0;
  std::span<Batch> filled() { return {batches.data(), used}; }
};
using ShardBatchesPtr = std::shared_ptr<ShardBatches>;

}  // namespace evd
