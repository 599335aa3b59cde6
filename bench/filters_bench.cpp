// Every classical filter, single thread, on the real DAVIS346 recording (demo-01.aedat4, or a
// synthetic stream without it), in chunks of 4096 events as the pipeline hands them over; and,
// on the same recording and thread, the model and a filter through the whole pipeline.
// Run: build/bench/evdenoise_bench_filters
#include <benchmark/benchmark.h>

#include "bench/demo_recording.hpp"
#include "bench/shipped_model.hpp"
#include <evdenoise/denoiser.hpp>
#include <evdenoise/event_filter.hpp>
#include "stages/time_base.hpp"

namespace {

const std::vector<evd::Event>& recording() { return evd::bench::demo_recording(); }

void BM_Filter(benchmark::State& state, const char* spec) {
  const auto& events = recording();
  std::vector<evd::Decision> decisions(4096);
  std::uint64_t kept = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto filter = evd::make_filter(spec, {346, 260});
    state.ResumeTiming();
    for (std::size_t i = 0; i < events.size(); i += 4096) {
      const std::size_t n = std::min<std::size_t>(4096, events.size() - i);
      filter->decide(std::span<const evd::Event>(events.data() + i, n), std::span<evd::Decision>(decisions.data(), n));
      kept += decisions[0].keep;
    }
  }
  benchmark::DoNotOptimize(kept);
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK_CAPTURE(BM_Filter, baf, "baf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, nnb, "nnb")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, stcf_k2, "stcf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, liu_s1, "liu:s=1")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, liu_s2, "liu:s=2")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, khodamoradi, "khodamoradi")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, yang, "yang")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, refractory, "refractory")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, hotpixel, "hotpixel")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Filter, hotpixel_stcf, "hotpixel,stcf")->Unit(benchmark::kMillisecond);

// The streaming pipeline on the caller's thread alone (threads 1, batch 256): the paper's network
// (7Q, 2+2 layers, random weights: the speed of the architecture, not of a trained model), the
// shipped model's form (what it reads beside its graph, measured in the pipeline, and how it
// decides; random weights), or a filter.
void BM_Pipeline(benchmark::State& state, const char* what) {
  const auto& events = recording();
  const std::string spec = what;
  const auto model = std::make_shared<const evd::GnnTransformer>(spec == "model-shipped" ? evd::bench::shipped_form()
                                                                                         : evd::GnnTransformer::random(evd::ModelSpec{}, 7));
  std::uint64_t kept = 0;
  for (auto _ : state) {
    state.PauseTiming();
    evd::DenoiserConfig config;
    config.geometry = {346, 260};
    config.threads = 1;
    auto denoiser = spec.starts_with("model") ? std::make_unique<evd::Denoiser>(model, config)
                                    : std::make_unique<evd::Denoiser>(evd::make_filter(spec, config.geometry), config);
    denoiser->set_callback([&](std::span<const evd::Event>, std::span<const evd::Decision> d) { kept += d.front().keep; });
    state.ResumeTiming();
    denoiser->push(events);
    denoiser->flush();
  }
  benchmark::DoNotOptimize(kept);
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK_CAPTURE(BM_Pipeline, model, "model")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline, model_shipped, "model-shipped")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Pipeline, baf, "baf")->Unit(benchmark::kMillisecond);

// The floor a 3x3 timestamp filter can reach here: a bare loop with no score, no validity check
// and no time base, measured in the same run so that BAF and NNb can be read as a ratio to it.
void BM_BareTimestampLoop(benchmark::State& state) {
  const auto& events = recording();
  constexpr int kStride = 348;
  std::vector<std::uint8_t> keep(events.size());
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<std::int32_t> last(kStride * 262, evd::TimeBase::kNever);
    state.ResumeTiming();
    for (std::size_t i = 0; i < events.size(); ++i) {
      const auto& e = events[i];
      std::int32_t* at = last.data() + (e.y + 1) * kStride + e.x + 1;
      const auto now = static_cast<std::int32_t>(e.t);
      int support = 0;
      for (const int off : {-kStride - 1, -kStride, -kStride + 1, -1, 1, kStride - 1, kStride, kStride + 1})
        support += now - at[off] < 2000;
      keep[i] = support > 0;
      *at = now;
    }
    benchmark::DoNotOptimize(keep.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events.size() * state.iterations()));
}
BENCHMARK(BM_BareTimestampLoop)->Unit(benchmark::kMillisecond);

}  // namespace
BENCHMARK_MAIN();
