// `evdenoise bench`: the pipeline end to end on a real recording, looped to a target length, for
// each mode x thread count: throughput, per-event latency from push to decision, peak memory.
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "app/denoiser_flags.hpp"
#include "app/reader_flags.hpp"
#include "io/reader.hpp"

namespace evd::app {
namespace {

long peak_rss_kib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

struct Result {
  std::string mode;
  int threads;
  std::uint64_t events;
  double seconds, p50_us, p99_us, p999_us;
  long peak_rss_mib;
};

double percentile(std::vector<std::int64_t>& v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return static_cast<double>(v[k]) / 1000.0;
}

}  // namespace

Runner add_bench_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "end-to-end throughput and latency of the pipeline on a looped recording");
  struct Args {
    std::string in = "../shared/data/emlb-demo-davis346/demo-01.aedat4";
    std::string json = "bench.json";
    std::uint64_t events = 10'000'000;
    std::uint64_t sequential_events = 1'000'000;
    std::vector<std::string> modes{"sequential", "batch"};
    std::vector<int> threads{1, 2};
    ReaderFlags reader;
    DenoiserFlags denoiser;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "recording to loop")->capture_default_str();
  cmd->add_option("--events", a->events, "events per batch-mode run (the recording is looped)")->capture_default_str();
  cmd->add_option("--sequential-events", a->sequential_events, "events per sequential-mode run")->capture_default_str();
  cmd->add_option("--modes", a->modes, "modes to run")->capture_default_str();
  cmd->add_option("--thread-counts", a->threads, "thread counts to run")->capture_default_str();
  cmd->add_option("--json", a->json, "write the results here")->capture_default_str();
  a->reader.add_to(*cmd);
  a->denoiser.add_to(*cmd);
  return [a]() {
    auto reader = open_reader(a->in, a->reader.options());
    const Geometry geometry = reader->geometry();
    EventChunk recording, chunk;
    while (reader->read(chunk)) recording.append(chunk);
    if (recording.empty()) throw CLI::ValidationError("IN", "the recording holds no events");
    const std::int64_t period = recording.events.back().t - recording.events.front().t + 1;
    const auto model = a->denoiser.load_model();
    std::printf("%s: %zu events, looped; model %dQ %d layers, L %d, T %lld us, N_max %d; batch %zu\n", a->in.c_str(),
                recording.size(), model->spec().quantities, model->spec().layers, model->spec().L,
                static_cast<long long>(model->spec().T_us), model->spec().N_max, a->denoiser.batch);
    std::vector<Result> results;
    for (const std::string& mode : a->modes)
      for (int threads : a->threads) {
        DenoiserFlags flags = a->denoiser;
        flags.mode = mode;
        flags.threads = threads;
        // The program may set TBB's global limit for itself: `threads` workers plus this thread.
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads) + 1);
        Denoiser denoiser(model, flags.config(geometry));
        denoiser.record_latency(true);
        const std::uint64_t target = mode == "sequential" ? a->sequential_events : a->events;
        std::vector<Event> slice;
        std::uint64_t pushed = 0;
        const auto start = std::chrono::steady_clock::now();
        for (std::int64_t loop = 0; pushed < target; ++loop) {
          for (std::size_t i = 0; i < recording.size() && pushed < target; i += 4096) {
            const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>({4096, recording.size() - i, target - pushed}));
            slice.assign(recording.events.begin() + static_cast<long>(i), recording.events.begin() + static_cast<long>(i + n));
            for (auto& e : slice) e.t += loop * period;
            denoiser.push(slice);
            pushed += n;
          }
        }
        denoiser.flush();
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::vector<std::int64_t> lat = denoiser.take_latencies();
        std::vector<Decision> drain;
        denoiser.pull(drain);
        results.push_back({mode, threads, pushed, seconds, percentile(lat, 0.5), percentile(lat, 0.99), percentile(lat, 0.999),
                           peak_rss_kib() / 1024});
        const Result& r = results.back();
        std::fprintf(stderr, "  %-10s %d thread(s): %.2f Mev/s\n", mode.c_str(), threads, static_cast<double>(r.events) / r.seconds / 1e6);
      }
    std::printf("\n| mode | threads | events | Mev/s | ns/event | latency p50 (us) | p99 (us) | p99.9 (us) | peak RSS (MiB) |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|\n");
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : results) {
      const double rate = static_cast<double>(r.events) / r.seconds;
      std::printf("| %s | %d | %llu | %.2f | %.0f | %.1f | %.1f | %.1f | %ld |\n", r.mode.c_str(), r.threads,
                  static_cast<unsigned long long>(r.events), rate / 1e6, 1e9 / rate, r.p50_us, r.p99_us, r.p999_us, r.peak_rss_mib);
      out.push_back({{"mode", r.mode}, {"threads", r.threads}, {"events", r.events}, {"seconds", r.seconds}, {"events_per_s", rate},
                     {"latency_p50_us", r.p50_us}, {"latency_p99_us", r.p99_us}, {"latency_p999_us", r.p999_us},
                     {"peak_rss_mib", r.peak_rss_mib}});
    }
    std::ofstream(a->json) << out.dump(2) << "\n";
    std::printf("\nresults written to %s (peak RSS is the process's high-water mark so far)\n", a->json.c_str());
    return 0;
  };
}

}  // namespace evd::app
