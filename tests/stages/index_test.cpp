// The sharded index returns exactly the neighbours a brute-force scan of the stream returns
// (SYSTEM.md invariants), for shard counts 1, 2, 3 and 7 and several tile widths, on streams
// with events on tile borders, in corners and with equal timestamps.
#include <gtest/gtest.h>

#include "stages/shard_stage.hpp"
#include "tests/stages/brute_force.hpp"

namespace evd {
namespace {

bool same(const Neighbour& a, const Neighbour& b) { return a.t == b.t && a.dx == b.dx && a.dy == b.dy && a.p == b.p; }

TEST(NeighbourhoodIndex, SingleIndexEqualsBruteForce) {
  const Geometry g{40, 30};
  for (const Window w : {Window{2, 5000, 10}, Window{1, 800, 4}, Window{3, 100000, 12}}) {
    const auto events = test::crowded_stream(g, 4000, 3);
    NeighbourhoodIndex index(g, w);
    std::vector<Neighbour> got;
    for (std::size_t i = 0; i < events.size(); ++i) {
      index.query(events[i], got);
      const auto want = test::brute_force_neighbours(events, i, w);
      ASSERT_EQ(got.size(), want.size()) << "event " << i;
      for (std::size_t j = 0; j < got.size(); ++j) ASSERT_TRUE(same(got[j], want[j])) << "event " << i << " neighbour " << j;
      index.insert(events[i]);
    }
  }
}

// The index keeps times as 32-bit offsets and moves their base every 2^30 us: streams that jump
// by about that much, with the deepest window allowed, must still match.
TEST(NeighbourhoodIndex, LongStreamsWithTimeJumpsEqualBruteForce) {
  const Geometry g{12, 10};
  auto events = test::crowded_stream(g, 3000, 5);
  std::int64_t offset = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    if (i % 300 == 299) offset += (std::int64_t{1} << 29) + static_cast<std::int64_t>(i % 7) * 1000;
    events[i].t += offset;
  }
  for (const Window w : {Window{2, 5000, 10}, Window{2, std::int64_t{1} << 29, 10}}) {
    NeighbourhoodIndex index(g, w);
    std::vector<Neighbour> got;
    for (std::size_t i = 0; i < events.size(); ++i) {
      index.query(events[i], got);
      const auto want = test::brute_force_neighbours(events, i, w);
      ASSERT_EQ(got.size(), want.size()) << "T " << w.T_us << ", event " << i;
      for (std::size_t j = 0; j < got.size(); ++j) ASSERT_TRUE(same(got[j], want[j])) << "event " << i << " neighbour " << j;
      index.insert(events[i]);
    }
  }
}

TEST(NeighbourhoodIndex, RefusesTimeGoingBackAndQueriesOutsideItsColumns) {
  const Geometry g{8, 4};
  NeighbourhoodIndex index(g, Window{}, {true, true, true, true, false, false, false, false});
  index.insert(Event{100, 5, 1, 1});  // within L of column 3: kept for it
  std::vector<Neighbour> got;
  index.query(Event{120, 3, 1, 0}, got);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].dx, 2);
  EXPECT_THROW(index.insert(Event{99, 1, 1, 0}), std::invalid_argument);
  EXPECT_THROW(index.query(Event{130, 4, 1, 0}, got), std::invalid_argument);
}

// Rebuilds each event's neighbour list from the graphs the shards built (features are exact
// functions of dx, dy and age), and checks every event is built by exactly one shard.
TEST(ShardStage, ShardsTogetherEqualBruteForce) {
  const Geometry g{64, 20};
  const Window w{2, 3000, 10};
  const auto events = test::crowded_stream(g, 3000, 8);
  for (int shards : {1, 2, 3, 7})
    for (int tile : {8, 16, 32}) {
      std::vector<std::unique_ptr<ShardStage>> stages;
      for (int s = 0; s < shards; ++s) stages.push_back(std::make_unique<ShardStage>(g, w, ShardLayout{shards, tile}, s, 64));
      std::vector<int> built(events.size(), 0);
      std::vector<std::uint8_t> nodes(events.size(), 0);
      std::vector<std::vector<float>> ages(events.size());
      for (std::size_t start = 0, seq = 0; start < events.size(); start += 500, ++seq) {
        auto chunk = std::make_shared<WorkChunk>();
        chunk->seq = seq;
        chunk->first_event = start;
        chunk->events.assign(events.begin() + static_cast<long>(start), events.begin() + static_cast<long>(std::min(events.size(), start + 500)));
        chunk->decisions.resize(chunk->events.size());
        for (auto& stage : stages) {
          const auto part = stage->process(chunk);
          for (const auto& b : part->filled())
            for (std::size_t j = 0; j < b.index.size(); ++j) {
              const std::size_t i = start + b.index[j];
              ++built[i];
              nodes[i] = b.graphs.nodes[j];
              for (int k = 1; k < b.graphs.nodes[j]; ++k) ages[i].push_back(b.graphs.t(k, j));
            }
        }
      }
      for (std::size_t i = 0; i < events.size(); ++i) {
        ASSERT_EQ(built[i], 1) << shards << " shards, tile " << tile << ", event " << i;
        const auto want = test::brute_force_neighbours(events, i, w);
        ASSERT_EQ(nodes[i], want.size() + 1) << shards << " shards, tile " << tile << ", event " << i;
        GraphBatch ref;
        ref.reset(w.N_max, 1);
        for (std::size_t k = 0; k < want.size(); ++k) {
          ref.set_node(0, static_cast<int>(k + 1), want[k].dx, want[k].dy, events[i].t - want[k].t, w.L, w.T_us);
          ASSERT_EQ(ages[i][k], ref.t(static_cast<int>(k + 1), 0)) << "event " << i;
        }
      }
    }
}

}  // namespace
}  // namespace evd
