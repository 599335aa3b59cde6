// The stages one by one, on the real DAVIS346 recording (or a synthetic stream without it):
// index insert + query, graph building, the stream noise rate, and inference per batch size,
// with and without the noise calibration.
// Run: build/bench/evdenoise_bench_stages
#include <benchmark/benchmark.h>

#include <optional>

#include "bench/demo_recording.hpp"
#include "bench/shipped_calibration.hpp"

#include "model/gnn_transformer.hpp"
#include "stages/graph_builder.hpp"
#include "stages/noise_rate.hpp"
#include "stages/support_counts.hpp"
#include "stages/shard_stage.hpp"

namespace {

const std::vector<evd::Event>& recording() { return evd::bench::demo_recording(); }

const evd::Geometry kGeometry{346, 260};
const evd::Window kWindow{2, 50'000, 10};

void BM_IndexInsertQuery(benchmark::State& state) {
  const auto& events = recording();
  std::vector<evd::Neighbour> out;
  std::size_t found = 0;
  for (auto _ : state) {
    evd::NeighbourhoodIndex index(kGeometry, kWindow);
    for (std::size_t i = 0; i < events.size(); ++i) {
      index.query(events[i], out);
      found += out.size();
      index.insert(events[i]);
    }
  }
  benchmark::DoNotOptimize(found);
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_IndexInsertQuery)->Unit(benchmark::kMillisecond);

void BM_ShardGraphBuilding(benchmark::State& state) {
  const auto& events = recording();
  for (auto _ : state) {
    evd::ShardStage stage(kGeometry, kWindow, {1, 32}, 0, 256);
    for (std::size_t start = 0, seq = 0; start < events.size(); start += 4096, ++seq) {
      auto c = std::make_shared<evd::WorkChunk>();
      c->seq = seq;
      c->first_event = start;
      c->events.assign(events.begin() + static_cast<long>(start), events.begin() + static_cast<long>(std::min(events.size(), start + 4096)));
      c->decisions.resize(c->events.size());
      benchmark::DoNotOptimize(stage.process(c));
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_ShardGraphBuilding)->Unit(benchmark::kMillisecond);

// What a noise-calibrated model adds before the shards: one pass of the estimator over the stream.
void BM_NoiseRate(benchmark::State& state) {
  const auto& events = recording();
  std::vector<float> rates(events.size());
  for (auto _ : state) {
    evd::NoiseRateEstimator estimator(kGeometry, evd::NoiseRateParams{});
    for (std::size_t start = 0; start < events.size(); start += 512) {
      const std::size_t n = std::min<std::size_t>(512, events.size() - start);
      estimator.estimate(std::span(events).subspan(start, n), std::span(rates).subspan(start, n));
    }
    benchmark::DoNotOptimize(rates.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_NoiseRate)->Unit(benchmark::kMillisecond);

// The support counts of the shipped model's calibration, over the whole sensor in stream order;
// the argument is the square's radius (the shipped one's, and its neighbours).
void BM_SupportCounts(benchmark::State& state) {
  const auto& events = recording();
  evd::SupportCountParams params = evd::bench::shipped_calibration().support;
  params.radius = static_cast<int>(state.range(0));
  std::vector<std::uint8_t> counts(events.size() * params.windows());
  for (auto _ : state) {
    evd::SupportCounter counter(kGeometry, params);
    for (std::size_t start = 0; start < events.size(); start += 512) {
      const std::size_t n = std::min<std::size_t>(512, events.size() - start);
      counter.count(std::span(events).subspan(start, n), std::span(counts).subspan(start * params.windows(), n * params.windows()));
    }
    benchmark::DoNotOptimize(counts.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_SupportCounts)->ArgName("radius")->DenseRange(2, 4)->Unit(benchmark::kMillisecond);

// Arguments: batch size, and 1 for the noise calibration (the shipped model's form).
void BM_Inference(benchmark::State& state) {
  const auto batch_size = static_cast<std::size_t>(state.range(0));
  evd::ModelSpec spec;  // 7Q, 2 + 2 layers
  if (state.range(1)) spec.calibration = evd::bench::shipped_calibration();
  const evd::GnnTransformer model = evd::GnnTransformer::random(spec, 1);
  // Real graphs: the first events of the recording with their neighbours.
  const auto& events = recording();
  evd::NeighbourhoodIndex index(kGeometry, kWindow);
  std::vector<evd::Neighbour> out;
  evd::GraphBatch batch;
  const std::size_t windows = spec.calibration ? spec.calibration->support.windows() : 0;
  batch.reset(kWindow.N_max, batch_size, windows);
  std::vector<std::uint8_t> counts(windows);
  std::optional<evd::SupportCounter> counter;
  if (windows > 0) counter.emplace(kGeometry, spec.calibration->support);
  for (std::size_t i = 0; batch.size < batch_size; ++i) {
    const evd::Event& e = events[20'000 + i];
    index.query(e, out);
    evd::GraphBuilder(kWindow).append(batch, e, out);
    batch.noise_rate[batch.size - 1] = 1.f + static_cast<float>(i % 7);
    if (counter) counter->count(std::span(&e, 1), counts);
    for (std::size_t d = 0; d < windows; ++d) batch.support_counts[d * batch.capacity + batch.size - 1] = counts[d];
    index.insert(e);
  }
  std::vector<float> p(batch_size);
  for (auto _ : state) {
    model.score(batch, p.data());
    benchmark::DoNotOptimize(p.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(batch_size * state.iterations()));
}
BENCHMARK(BM_Inference)->ArgNames({"batch", "calibrated"})->ArgsProduct({{1, 16, 64, 256, 1024, 4096}, {0}})->Args({256, 1})->Args({4096, 1});

}  // namespace

BENCHMARK_MAIN();
