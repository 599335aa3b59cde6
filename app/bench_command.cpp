// `evdenoise bench`: the pipeline end to end on a real recording, looped to a target length, for
// each mode x thread count: throughput, per-event latency from push to decision (a histogram:
// recording it must not slow the run), peak memory.
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "app/denoiser_flags.hpp"
#include "app/reader_flags.hpp"
#include <evdenoise/reader.hpp>

namespace evd::app {
namespace {

// The process's peak resident memory since the last reset_peak_rss(), from /proc (Linux resets
// VmHWM when "5" is written to clear_refs); getrusage's figure, which cannot be reset, otherwise.
void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }
long peak_rss_kib() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

struct Result {
  std::string mode;
  int threads;
  std::uint64_t events;
  double seconds, p50_us, p99_us, p999_us, max_us;
  long peak_rss_mib;
};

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
    int repeat = 3;
    ReaderFlags reader;
    DenoiserFlags denoiser;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "recording to loop")->capture_default_str();
  cmd->add_option("--events", a->events, "events per batch-mode run (the recording is looped)")->capture_default_str();
  cmd->add_option("--sequential-events", a->sequential_events, "events per sequential-mode run")->capture_default_str();
  cmd->add_option("--modes", a->modes, "modes to run")->capture_default_str();
  cmd->add_option("--thread-counts", a->threads, "thread counts to run")->capture_default_str();
  cmd->add_option("--repeat", a->repeat, "rounds over all configurations; the median round is reported")->check(CLI::Range(1, 100))->capture_default_str();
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
    std::printf("%s: %zu events, looped; %s; batch %zu\n", a->in.c_str(), recording.size(),
                a->denoiser.describe(geometry, model).c_str(), a->denoiser.batch);
    // One run of one configuration: the recording looped to the target, pushed in slices of
    // 4096 while the decisions are pulled, as a user would.
    const auto run = [&](const std::string& mode, int threads) {
      DenoiserFlags flags = a->denoiser;
      flags.mode = mode;
      flags.threads = threads;
      // The program may set TBB's global limit for itself: `threads` in all, this thread included.
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
      reset_peak_rss();
      const auto made = flags.make(geometry, model);
      Denoiser& denoiser = *made;
      denoiser.record_latency(true);
      const std::uint64_t target = mode == "sequential" ? a->sequential_events : a->events;
      std::vector<Event> slice;
      std::vector<Decision> drain;
      std::uint64_t pushed = 0, decided = 0;
      const auto start = std::chrono::steady_clock::now();
      for (std::int64_t loop = 0; pushed < target; ++loop) {
        for (std::size_t i = 0; i < recording.size() && pushed < target; i += 4096) {
          const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>({4096, recording.size() - i, target - pushed}));
          slice.assign(recording.events.begin() + static_cast<long>(i), recording.events.begin() + static_cast<long>(i + n));
          for (auto& e : slice) e.t += loop * period;
          denoiser.push(slice);
          decided += denoiser.pull(drain);
          drain.clear();
          pushed += n;
        }
      }
      denoiser.flush();
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const LatencyHistogram lat = denoiser.take_latencies();
      decided += denoiser.pull(drain);
      if (decided != pushed) throw std::runtime_error("bench: " + std::to_string(pushed) + " events in, " + std::to_string(decided) + " decisions out");
      if (lat.count() != pushed) throw std::runtime_error("bench: " + std::to_string(lat.count()) + " latencies for " + std::to_string(pushed) + " events");
      return Result{mode, threads, pushed, seconds, lat.quantile_ns(0.5) / 1e3, lat.quantile_ns(0.99) / 1e3, lat.quantile_ns(0.999) / 1e3,
                    static_cast<double>(lat.max_ns()) / 1e3, peak_rss_kib() / 1024};
    };
    // Rounds run every configuration once, in turn, so that what the shared machine does to one
    // round it does to all its configurations; ratios are taken within a round.
    struct Config {
      std::string mode;
      int threads;
      std::vector<Result> rounds;
      std::vector<double> rates_in_order;  // events/s, round by round
    };
    std::vector<Config> configs;
    for (const std::string& mode : a->modes)
      for (int threads : a->threads) configs.push_back({mode, threads, {}, {}});
    for (int round = 0; round < a->repeat; ++round)
      for (auto& c : configs) {
        c.rounds.push_back(run(c.mode, c.threads));
        const Result& r = c.rounds.back();
        c.rates_in_order.push_back(static_cast<double>(r.events) / r.seconds);
        std::fprintf(stderr, "  round %d/%d  %-10s %d thread(s): %.2f Mev/s\n", round + 1, a->repeat, c.mode.c_str(), c.threads,
                     static_cast<double>(r.events) / r.seconds / 1e6);
      }
    const auto rate_of = [](const Result& r) { return static_cast<double>(r.events) / r.seconds; };
    const auto median = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v.empty() ? 0.0 : v[v.size() / 2];
    };
    std::printf("\n| mode | threads | events | Mev/s (median of %d) | range | ns/event | latency p50 (us) | p99 (us) | p99.9 (us) | max (us) | peak RSS (MiB) |\n", a->repeat);
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
    nlohmann::json out = {{"input", a->in}, {"rounds", a->repeat}, {"batch", a->denoiser.batch}, {"results", nlohmann::json::array()}};
    for (auto& c : configs) {
      // The median round by throughput stands for the configuration, latencies included.
      std::sort(c.rounds.begin(), c.rounds.end(), [&](const Result& x, const Result& y) { return rate_of(x) < rate_of(y); });
      const Result& r = c.rounds[c.rounds.size() / 2];
      const double rate = rate_of(r);
      std::printf("| %s | %d | %llu | %.2f | %.2f-%.2f | %.0f | %.1f | %.1f | %.1f | %.0f | %ld |\n", r.mode.c_str(), r.threads,
                  static_cast<unsigned long long>(r.events), rate / 1e6, rate_of(c.rounds.front()) / 1e6, rate_of(c.rounds.back()) / 1e6,
                  1e9 / rate, r.p50_us, r.p99_us, r.p999_us, r.max_us, r.peak_rss_mib);
      out["results"].push_back({{"mode", r.mode}, {"threads", r.threads}, {"events", r.events}, {"events_per_s", rate},
                                {"events_per_s_each_round", c.rates_in_order}, {"latency_p50_us", r.p50_us}, {"latency_p99_us", r.p99_us},
                                {"latency_p999_us", r.p999_us}, {"latency_max_us", r.max_us}, {"peak_rss_mib", r.peak_rss_mib}});
    }
    // Scaling: per round, each thread count against the first, then the median over rounds.
    for (const std::string& mode : a->modes) {
      const Config* base = nullptr;
      for (const auto& c : configs)
        if (c.mode == mode && (!base || c.threads < base->threads)) base = &c;
      for (const auto& c : configs) {
        if (c.mode != mode || &c == base) continue;
        std::vector<double> ratios;
        for (int i = 0; i < a->repeat; ++i) ratios.push_back(c.rates_in_order[static_cast<std::size_t>(i)] / base->rates_in_order[static_cast<std::size_t>(i)]);
        const double m = median(ratios);
        std::printf("%s: %d threads / %d thread(s) = %.2fx (median over rounds of the ratio within a round)\n", mode.c_str(), c.threads, base->threads, m);
        out["scaling"].push_back({{"mode", mode}, {"threads", c.threads}, {"over_threads", base->threads}, {"ratio_median", m}, {"ratios", ratios}});
      }
    }
    std::ofstream(a->json) << out.dump(2) << "\n";
    std::printf("\nresults written to %s (peak RSS: the process's, during the run; it includes the recording held in memory)\n", a->json.c_str());
    return 0;
  };
}

}  // namespace evd::app
