// The stages one by one, on the real DAVIS346 recording (or a synthetic stream without it):
// index insert + query, graph building, the stream noise rate, support counts and pixel activity,
// all the shipped model's stream measures, and inference per batch size, for the paper's network
// and the shipped model's form.
// Run: build/bench/evdenoise_bench_stages
#include <benchmark/benchmark.h>


#include "bench/demo_recording.hpp"
#include "bench/shipped_model.hpp"

#include "model/gnn_transformer.hpp"
#include "stages/adaptive_threshold.hpp"
#include "stages/graph_builder.hpp"
#include "stages/hot_pixel_memory.hpp"
#include "stages/noise_rate.hpp"
#include "stages/pixel_activity.hpp"
#include "stages/stream_measures.hpp"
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

// What a noise-calibrated model adds before the shards: one pass of the estimator over the stream;
// with the argument 1 also the event rate (the shipped model's stream inputs read both).
void BM_NoiseRate(benchmark::State& state) {
  const auto& events = recording();
  std::vector<float> rates(events.size()), event_rates(state.range(0) ? events.size() : 0);
  for (auto _ : state) {
    evd::NoiseRateEstimator estimator(kGeometry, evd::NoiseRateParams{});
    for (std::size_t start = 0; start < events.size(); start += 512) {
      const std::size_t n = std::min<std::size_t>(512, events.size() - start);
      estimator.estimate(std::span(events).subspan(start, n), std::span(rates).subspan(start, n),
                         event_rates.empty() ? std::span<float>{} : std::span(event_rates).subspan(start, n));
    }
    benchmark::DoNotOptimize(rates.data());
    benchmark::DoNotOptimize(event_rates.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_NoiseRate)->ArgName("event_rate")->DenseRange(0, 1)->Unit(benchmark::kMillisecond);

// The support counts of the standard square and windows (those of the shipped model), over the
// whole sensor in stream order; the argument is the square's radius (the standard one's, and its
// neighbours).
void BM_SupportCounts(benchmark::State& state) {
  const auto& events = recording();
  evd::SupportCountParams params = evd::SupportCountParams::standard();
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
BENCHMARK(BM_SupportCounts)->ArgName("radius")->DenseRange(2, 5)->Unit(benchmark::kMillisecond);

// The pixel activity over the whole sensor in stream order.
void BM_PixelActivity(benchmark::State& state) {
  const auto& events = recording();
  std::vector<float> own(events.size()), around(events.size());
  for (auto _ : state) {
    evd::PixelActivity activity(kGeometry);
    for (std::size_t start = 0; start < events.size(); start += 512) {
      const std::size_t n = std::min<std::size_t>(512, events.size() - start);
      activity.measure(std::span(events).subspan(start, n), std::span(own).subspan(start, n), std::span(around).subspan(start, n));
    }
    benchmark::DoNotOptimize(own.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_PixelActivity)->Unit(benchmark::kMillisecond);

// Everything the shipped model reads beside its graph, as the pipeline measures it before the
// shards (rates, support counts, pixel activity; with its probes when it has an operating point).
void BM_StreamMeasures(benchmark::State& state) {
  const auto& events = recording();
  const evd::ModelSpec& spec = evd::bench::shipped_model().spec();
  const std::uint32_t every = spec.operating_point ? spec.operating_point->probe_every : 0;
  evd::EventMeasures measures, probe_measures;
  for (auto _ : state) {
    evd::StreamMeter meter(kGeometry, spec.measures());
    for (std::size_t start = 0; start < events.size(); start += 512) {
      const std::size_t n = std::min<std::size_t>(512, events.size() - start);
      std::vector<evd::Probe> probes;
      for (std::size_t i = 0; every && i < n; i += every) probes.push_back({evd::probe_at(start + i, events[start + i].t, kGeometry), static_cast<std::uint32_t>(i), 1.f});
      meter.measure(std::span(events).subspan(start, n), probes, measures, probe_measures);
      benchmark::DoNotOptimize(measures.noise_rate.data());
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_StreamMeasures)->Unit(benchmark::kMillisecond);

// The in-order decision at an adaptive operating point, per event: the shipped file's settings,
// the recording's times, logits from a mixture of noise (around -4) and signal (around +3), a
// probe every probe_every events.
void BM_AdaptiveThreshold(benchmark::State& state) {
  const auto& events = recording();
  const evd::OperatingPointParams params = evd::bench::shipped_model().spec().operating_point.value_or(evd::OperatingPointParams{});
  std::vector<float> logits(events.size());
  std::uint32_t seed = 1;
  const auto uniform = [&seed] { return static_cast<float>((seed = seed * 1664525u + 1013904223u) >> 8) / 16777216.f; };
  for (auto& z : logits) z = uniform() < 0.5f ? -4.f + 4.f * (uniform() - 0.5f) : 3.f + 6.f * (uniform() - 0.5f);
  std::size_t kept = 0;
  for (auto _ : state) {
    evd::AdaptiveThreshold threshold(params, 0.2f);
    for (std::size_t i = 0; i < events.size(); ++i) {
      kept += threshold.decide(logits[i], events[i].t);
      if (i % params.probe_every == 0) threshold.probe(-4.f + 4.f * (uniform() - 0.5f), 10.0);
    }
  }
  benchmark::DoNotOptimize(kept);
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_AdaptiveThreshold)->Unit(benchmark::kMillisecond);

// The hot-pixel memory after the cut, per event in stream order: the shipped file's settings, the
// recording's events, a third of them removed by the model.
void BM_HotPixelMemory(benchmark::State& state) {
  const auto& events = recording();
  evd::HotPixelMemoryParams params = evd::bench::shipped_model().spec().operating_point.value_or(evd::OperatingPointParams{}).hot_memory;
  if (!params.on()) params = {40, 524'288, 0.35};
  std::vector<std::uint8_t> keep(events.size());
  std::uint32_t seed = 1;
  for (auto& k : keep) k = ((seed = seed * 1664525u + 1013904223u) >> 8) % 3 != 0;
  std::size_t kept = 0;
  for (auto _ : state) {
    evd::HotPixelMemory memory(kGeometry, params);
    for (std::size_t i = 0; i < events.size(); ++i) kept += memory.decide(events[i], keep[i] != 0);
  }
  benchmark::DoNotOptimize(kept);
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_HotPixelMemory)->Unit(benchmark::kMillisecond);

// Arguments: batch size, and 1 for the shipped model's form (what it reads beside its graph).
void BM_Inference(benchmark::State& state) {
  const auto batch_size = static_cast<std::size_t>(state.range(0));
  const evd::GnnTransformer model = state.range(1) ? evd::bench::shipped_form() : evd::GnnTransformer::random(evd::ModelSpec{}, 1);
  const evd::ModelSpec& spec = model.spec();
  // Real graphs: the first events of the recording with their neighbours.
  const auto& events = recording();
  evd::NeighbourhoodIndex index(kGeometry, kWindow);
  std::vector<evd::Neighbour> out;
  evd::GraphBatch batch;
  const evd::MeasureSpec measured = spec.measures();
  batch.reset(kWindow.N_max, batch_size, measured.support.windows());
  evd::StreamMeter meter(kGeometry, measured);
  evd::EventMeasures measures, none;
  for (std::size_t i = 0; batch.size < batch_size; ++i) {
    const evd::Event& e = events[20'000 + i];
    index.query(e, out);
    evd::GraphBuilder(kWindow).append(batch, e, out);
    meter.measure(std::span(&e, 1), {}, measures, none);
    if (measured.any()) evd::copy_measures(measures, 0, batch, batch.size - 1);
    index.insert(e);
  }
  std::vector<float> p(batch_size);
  for (auto _ : state) {
    model.score(batch, p.data());
    benchmark::DoNotOptimize(p.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(batch_size * state.iterations()));
}
BENCHMARK(BM_Inference)->ArgNames({"batch", "shipped"})->ArgsProduct({{1, 16, 64, 256, 1024, 4096}, {0}})->Args({256, 1})->Args({4096, 1});

}  // namespace

BENCHMARK_MAIN();
