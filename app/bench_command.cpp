// `evdenoise bench`: the pipeline end to end on a real recording, looped to a target length, for
// each mode x thread count: throughput, per-event latency from push to decision (a histogram:
// recording it must not slow the run), peak memory. Paced (--rate, or --load as shares of the
// capacity it measures first): events arrive at a set rate, as from a sensor, and the latency
// counts from each one's arrival; its distribution is also drawn as a PNG.
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <nlohmann/json.hpp>

#include <thread>

#include "app/commands.hpp"
#include "app/cpu_watch.hpp"
#include "app/denoiser_flags.hpp"
#include "app/live_flags.hpp"
#include "io/chart.hpp"
#include "app/reader_flags.hpp"
#include <evdenoise/reader.hpp>

namespace evd::app {
namespace {

// The process's peak resident memory since the last reset_peak_rss(), from /proc (Linux resets
// VmHWM when "5" is written to clear_refs); getrusage's figure, which cannot be reset, otherwise.
void reset_peak_rss() { std::ofstream("/proc/self/clear_refs") << "5"; }
// A "Key:   N kB" line of /proc/self/status, in KiB; -1 when it has none.
long status_kib(const char* key) {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind(key, 0) == 0) return std::stol(line.substr(std::strlen(key)));
  return -1;
}
long peak_rss_kib() {
  if (const long kib = status_kib("VmHWM:"); kib >= 0) return kib;
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}
long rss_kib() { return std::max(0L, status_kib("VmRSS:")); }
// The CPU time the process has used, user and system, in seconds.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  const auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) / 1e6; };
  return s(u.ru_utime) + s(u.ru_stime);
}

struct Result {
  std::string mode;
  int threads;
  std::uint64_t events;
  double seconds, p50_us, p99_us, p999_us, max_us;
  long peak_rss_mib;
};

struct PacedResult {
  std::string label;
  double target_rate = 0, achieved_rate = 0;
  std::uint64_t events = 0, shed = 0, dropped = 0;
  // Slices pushed more than 5 ms after they were due, and the latest push: lateness before the
  // denoiser had the events (the pacer woke late, or was still inside the last push()).
  std::uint64_t late_slices = 0;
  double max_late_ms = 0;
  LatencyHistogram latency;
  std::vector<long> rss_kib;               // once a second
  std::vector<std::uint64_t> shed_so_far;  // shed and dropped, once a second
  std::vector<double> cpu_so_far;          // the process's CPU seconds, once a second
  // The model's CPU time per event each second (DenoiserCounts::model_cpu_ns_sampled; 0 for a
  // second with no batch timed): a slower CPU, told apart from more load.
  std::vector<double> model_ns_per_event;
  // Times a CPU was taken from the whole program (app/cpu_watch.hpp), and how many were watched.
  std::vector<CpuWatch::Gap> cpu_gaps;
  std::size_t cpus_watched = 0;
  // The runs of shedding, and why each began (Denoiser::shed_episodes()).
  std::vector<ShedEpisode> episodes;
  std::uint64_t episode_count = 0;
};

// Whether anything was shed or dropped in second k of the run.
bool sheds_in_second(const PacedResult& r, std::size_t k) {
  const std::uint64_t before = r.shed_so_far[k], after = k + 1 < r.shed_so_far.size() ? r.shed_so_far[k + 1] : r.shed + r.dropped;
  return after > before;
}

// The seconds of a run in which something was shed or dropped, and how many of them had a CPU
// gap (the machine's stall) overlapping that second or the one before it (chunks shed once the
// oldest undecided one is half to three quarters of the budget old, which can be a budget after
// the stall began).
std::pair<std::size_t, std::size_t> shedding_seconds_with_cpu_gaps(const PacedResult& r) {
  std::size_t shedding = 0, with_gap = 0;
  for (std::size_t k = 0; k < r.shed_so_far.size(); ++k) {
    if (!sheds_in_second(r, k)) continue;
    ++shedding;
    const double from = static_cast<double>(k) - 1, to = static_cast<double>(k) + 1;
    with_gap += std::any_of(r.cpu_gaps.begin(), r.cpu_gaps.end(), [&](const CpuWatch::Gap& g) { return g.end_s >= from && g.end_s - g.ms / 1e3 <= to; });
  }
  return {shedding, with_gap};
}

// The seconds in which the model's CPU time per event was more than `factor` times the run's
// median (the host slowed the CPU), and how many of the seconds with shedding had one at that
// second or the one before (as for the CPU gaps).
struct SlowSeconds {
  double median_ns = 0;
  std::size_t slow = 0, shedding_beside_slow = 0;
};
SlowSeconds slow_model_seconds(const PacedResult& r, double factor) {
  SlowSeconds out;
  std::vector<double> measured;
  for (double ns : r.model_ns_per_event)
    if (ns > 0) measured.push_back(ns);
  if (measured.empty()) return out;
  std::nth_element(measured.begin(), measured.begin() + static_cast<long>(measured.size() / 2), measured.end());
  out.median_ns = measured[measured.size() / 2];
  const auto slow_at = [&](std::size_t k) { return k < r.model_ns_per_event.size() && r.model_ns_per_event[k] > factor * out.median_ns; };
  for (std::size_t k = 0; k < r.model_ns_per_event.size(); ++k) out.slow += slow_at(k);
  for (std::size_t k = 0; k < r.shed_so_far.size(); ++k)
    if (sheds_in_second(r, k)) out.shedding_beside_slow += slow_at(k) || (k > 0 && slow_at(k - 1));
  return out;
}

// Events arrive at `rate` per second: the recording looped (its own times, shifted a period per
// loop), a slice (about a millisecond's worth) pushed when its last event is due, with that due
// time as its arrival, so that a pipeline that falls behind shows it in the latency. Between slices the
// pacer spins (`spin`) or sleeps: a sleeping thread on a VM can wake tens of milliseconds late
// (bench/wakeup-gaps.py), a lateness of the simulated source rather than of the pipeline.
// `cpu_gap_ms`: the CPU gaps worth noting (app/cpu_watch.hpp).
PacedResult paced_run(Denoiser& denoiser, const EventChunk& recording, std::int64_t period, double rate, double seconds, bool spin, double cpu_gap_ms) {
  using clock = std::chrono::steady_clock;
  PacedResult r;
  r.target_rate = rate;
  denoiser.record_latency(true);
  std::vector<Event> slice;
  std::vector<Decision> drain;
  std::uint64_t pushed = 0;
  CpuWatch watch(cpu_gap_ms);
  const auto start = clock::now();
  auto next_sample = start;
  DenoiserCounts last_sample;
  for (;;) {
    const auto now = clock::now();
    const double elapsed = std::chrono::duration<double>(now - start).count();
    if (elapsed >= seconds || stop_requested()) break;
    if (now >= next_sample) {
      r.rss_kib.push_back(rss_kib());
      const DenoiserCounts c = denoiser.counts();
      r.shed_so_far.push_back(c.shed + c.dropped);
      r.cpu_so_far.push_back(cpu_seconds());
      if (r.shed_so_far.size() > 1) {
        const std::uint64_t events = c.model_events_sampled - last_sample.model_events_sampled;
        r.model_ns_per_event.push_back(events ? static_cast<double>(c.model_cpu_ns_sampled - last_sample.model_cpu_ns_sampled) / static_cast<double>(events) : 0);
      }
      last_sample = c;
      next_sample += std::chrono::seconds(1);
    }
    // Slices of a 1024th of a second (at least 64 events), each handed on when its last event is
    // due, as a sensor's driver hands on packets (and as `filter --realtime` paces a file).
    const std::uint64_t n = std::min<std::uint64_t>(std::max<std::uint64_t>(64, static_cast<std::uint64_t>(rate / 1024)),
                                                    recording.size() - pushed % recording.size());
    if (static_cast<std::uint64_t>(elapsed * rate) < pushed + n) {
      const double wait_s = static_cast<double>(pushed + n) / rate - elapsed;
      if (spin) std::this_thread::yield();
      else std::this_thread::sleep_for(std::chrono::duration<double>(std::min(wait_s, 1e-3)));
      continue;
    }
    const std::uint64_t at = pushed % recording.size();
    const std::int64_t shift = static_cast<std::int64_t>(pushed / recording.size()) * period;
    slice.assign(recording.events.begin() + static_cast<long>(at), recording.events.begin() + static_cast<long>(at + n));
    for (Event& e : slice) e.t += shift;
    const auto arrived = start + std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(static_cast<double>(pushed + n) / rate));
    const double late_ms = std::chrono::duration<double, std::milli>(clock::now() - arrived).count();
    r.late_slices += late_ms > 5;
    r.max_late_ms = std::max(r.max_late_ms, late_ms);
    denoiser.push(slice, arrived);
    denoiser.pull(drain);
    drain.clear();
    pushed += n;
  }
  denoiser.flush();
  const double took = std::chrono::duration<double>(clock::now() - start).count();
  r.cpu_gaps = watch.stop();
  r.cpus_watched = watch.cpus().size();
  denoiser.pull(drain);
  r.events = pushed;
  r.achieved_rate = static_cast<double>(pushed) / took;
  r.latency = denoiser.take_latencies();
  if (r.latency.count() != pushed)
    throw std::runtime_error("bench: " + std::to_string(r.latency.count()) + " latencies for " + std::to_string(pushed) + " events");
  const DenoiserCounts c = denoiser.counts();
  if (c.kept + c.removed != pushed) throw std::runtime_error("bench: " + std::to_string(pushed) + " events in, " + std::to_string(c.kept + c.removed) + " decided");
  r.shed = c.shed;
  r.dropped = c.dropped;
  r.episodes = denoiser.shed_episodes();
  r.episode_count = denoiser.shed_episode_count();
  return r;
}

// The latency distributions as one chart: the share of events per twentieth of a decade.
void write_latency_png(const std::string& path, const std::vector<PacedResult>& runs, const std::string& title) {
  Chart chart{title, "latency from arrival to decision: log10(us)", "events (%)", std::nullopt, std::nullopt, 0.0, std::nullopt, false, {}};
  for (const PacedResult& r : runs) {
    std::map<int, std::uint64_t> bins;
    for (const auto& [ns, count] : r.latency.buckets()) bins[static_cast<int>(std::floor(std::log10(std::max(ns, 1.0) / 1e3) * 20))] += count;
    ChartSeries s{r.label, {}, {}, false, true};
    if (!bins.empty())
      for (int b = bins.begin()->first; b <= bins.rbegin()->first; ++b) {
        s.x.push_back((b + 0.5) / 20.0);
        s.y.push_back(100.0 * static_cast<double>(bins.count(b) ? bins[b] : 0) / static_cast<double>(std::max<std::uint64_t>(1, r.latency.count())));
      }
    chart.series.push_back(std::move(s));
  }
  write_charts_png(path, {chart});
}

// The results as JSON into `path` (none when empty); a file that cannot be written is an error
// that names it, not a run that seems to have saved what it measured.
void write_results(const std::string& path, const nlohmann::json& out) {
  if (path.empty()) return;
  std::ofstream file(path);
  file << out.dump(2) << "\n";
  file.close();
  if (!file) throw std::runtime_error(path + ": cannot write the bench's results");
  std::printf("\nresults written to %s\n", path.c_str());
}

}  // namespace

Runner add_bench_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "end-to-end throughput and latency of the pipeline on a looped recording");
  struct Args {
    std::string in = "../shared/data/emlb-demo-davis346/demo-01.aedat4";
    std::string json;  // none unless asked
    std::uint64_t events = 10'000'000;
    std::uint64_t sequential_events = 1'000'000;
    std::vector<std::string> modes{"sequential", "batch"};
    std::vector<int> threads{1, 2};
    int repeat = 3;
    double rate = 0;
    std::vector<double> load;
    double seconds = 10;
    std::string histogram = "bench-latency.png";
    std::string pacer = "sleep";
    bool lock_memory = false;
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
  cmd->add_option("--json", a->json, "also write the results to this file, as JSON");
  cmd->add_option("--rate", a->rate, "paced: events arrive at this many per second (batch mode, --threads, --overload)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--load", a->load, "paced: at these percentages of the capacity, measured first unpaced (e.g. 25 50 90 150)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seconds", a->seconds, "paced: how long each paced run lasts")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--histogram", a->histogram, "paced: the latency distributions as a PNG")->capture_default_str();
  cmd->add_option("--pacer", a->pacer, "paced: between slices the source thread spins (a sensor that is never late) or sleeps")
      ->check(CLI::IsMember({"spin", "sleep"}))
      ->capture_default_str();
  cmd->add_flag("--lock-memory", a->lock_memory, "paced: keep the program's memory in RAM (mlockall), as `filter --lock-memory` does");
  a->reader.add_to(*cmd);
  a->denoiser.add_to(*cmd);
  return [a]() {
    // A results file that cannot be written fails now, not after the minutes of the run.
    if (!a->json.empty() && !std::ofstream(a->json, std::ios::app)) throw std::runtime_error(a->json + ": cannot write the bench's results");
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
      flags.overload = "block";  // unpaced: the capacity, everything decided by the model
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
    if (a->rate > 0 || !a->load.empty()) {
      install_stop_handlers();
      DenoiserFlags flags = a->denoiser;
      flags.mode = "batch";
      const int tbb_threads = threads_for_tbb(flags.config(geometry));
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(tbb_threads));
      std::vector<double> rates;
      double capacity = 0;
      if (!a->load.empty()) {
        std::vector<double> measured;
        for (int round = 0; round < a->repeat; ++round) {
          const Result r = run("batch", flags.threads);
          measured.push_back(static_cast<double>(r.events) / r.seconds);
          std::fprintf(stderr, "  capacity round %d/%d: %.2f Mev/s\n", round + 1, a->repeat, measured.back() / 1e6);
        }
        std::sort(measured.begin(), measured.end());
        capacity = measured[measured.size() / 2];
        for (double percent : a->load) rates.push_back(capacity * percent / 100);
      }
      if (a->rate > 0) rates.push_back(a->rate);
      const std::string policy = flags.overload.empty() ? "block" : flags.overload;
      if (flags.overload.empty()) flags.overload = "block";
      if (capacity > 0) std::printf("capacity (unpaced, batch, %d threads, median of %d): %.2f Mev/s\n", flags.threads, a->repeat, capacity / 1e6);
      const std::string threads_said =
          std::to_string(flags.threads) + (tbb_threads > flags.threads ? " threads beside the source's" : " threads, the source's included");
      const std::string memory = a->lock_memory ? lock_memory_in_ram() : "not locked";
      std::printf("paced: overload %s, %s, memory %s\n", policy.c_str(), threads_said.c_str(), memory.c_str());
      // A backlog half the budget old can shed (pipeline/shed_rule.hpp): a CPU gap that long can be its cause.
      const double cpu_gap_ms = flags.max_latency_ms / 2;
      std::printf("\n| load | rate (Mev/s) | achieved | latency p50 (ms) | p99 (ms) | p99.9 (ms) | max (ms) | shed | dropped | slices pushed >5 ms late | latest push (ms) | RSS after 1 min, min-max (MiB) | CPU gaps > %.0f ms: count, largest (ms) | seconds shedding: all, with a CPU gap |\n", cpu_gap_ms);
      std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
      std::fflush(stdout);  // a watcher of the output knows the paced runs have begun
      std::vector<PacedResult> runs;
      nlohmann::json out = {{"input", a->in}, {"capacity_events_per_s", capacity}, {"overload", policy},
                            {"max_latency_ms", flags.max_latency_ms}, {"threads", flags.threads}, {"memory", memory},
                            {"paced", nlohmann::json::array()}};
      std::vector<std::string> notes;
      constexpr double kSlowFactor = 1.5;
      for (std::size_t k = 0; k < rates.size() && !stop_requested(); ++k) {
        const auto made = flags.make(geometry, model);
        PacedResult r = paced_run(*made, recording, period, rates[k], a->seconds, a->pacer == "spin", cpu_gap_ms);
        r.label = k < a->load.size() ? std::to_string(static_cast<int>(a->load[k])) + " %" : std::to_string(rates[k] / 1e6).substr(0, 4) + " Mev/s";
        // RSS from the first minute on when the run is that long, else from its second half.
        const std::size_t from = r.rss_kib.size() > 60 ? 60 : r.rss_kib.size() / 2;
        const auto [lo, hi] = r.rss_kib.size() > from ? std::minmax_element(r.rss_kib.begin() + static_cast<long>(from), r.rss_kib.end())
                                                         : std::pair{r.rss_kib.end(), r.rss_kib.end()};
        const double lo_mib = lo == r.rss_kib.end() ? 0 : static_cast<double>(*lo) / 1024, hi_mib = hi == r.rss_kib.end() ? 0 : static_cast<double>(*hi) / 1024;
        const auto ms = [&](double q) { return r.latency.quantile_ns(q) / 1e6; };
        double largest_gap_ms = 0;
        for (const auto& g : r.cpu_gaps) largest_gap_ms = std::max(largest_gap_ms, g.ms);
        const auto [shedding, shedding_with_gap] = shedding_seconds_with_cpu_gaps(r);
        const SlowSeconds slow = slow_model_seconds(r, kSlowFactor);
        std::printf("| %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %llu | %llu | %llu | %.1f | %.0f-%.0f | %zu, %.1f (%zu CPUs watched) | %zu, %zu |\n",
                    r.label.c_str(), rates[k] / 1e6, r.achieved_rate / 1e6, ms(0.5), ms(0.99), ms(0.999), static_cast<double>(r.latency.max_ns()) / 1e6,
                    static_cast<unsigned long long>(r.shed), static_cast<unsigned long long>(r.dropped),
                    static_cast<unsigned long long>(r.late_slices), r.max_late_ms, lo_mib, hi_mib, r.cpu_gaps.size(), largest_gap_ms, r.cpus_watched,
                    shedding, shedding_with_gap);
        nlohmann::json episodes = nlohmann::json::array();
        for (const ShedEpisode& e : r.episodes)
          episodes.push_back({{"at_s", static_cast<double>(e.at_ns) / 1e9}, {"first_event", e.first_event}, {"events", e.events}, {"chunks", e.chunks},
                              {"cause", e.cause == ShedEpisode::Cause::graph_full ? "graph full" : "waited past the level"}, {"calm", e.calm}, {"slowed", e.slowed},
                              {"level_ms", static_cast<double>(e.level_ns) / 1e6}, {"oldest_waited_ms", static_cast<double>(e.oldest_waited_ns) / 1e6},
                              {"recent_hold_ms", static_cast<double>(e.recent_hold_ns) / 1e6}, {"chunks_in_graph", e.chunks_in_graph},
                              {"chunk_room", e.chunk_room}, {"ride_ended", describe(e.ride_ended)}, {"line", describe(e)}});
        for (std::size_t i = 0; i < std::min<std::size_t>(r.episodes.size(), 5); ++i) notes.push_back(r.label + ": shed " + describe(r.episodes[i]));
        if (r.episode_count > 5) notes.push_back(r.label + ": " + std::to_string(r.episode_count) + " runs of shedding in all (the JSON holds the first " + std::to_string(r.episodes.size()) + ")");
        nlohmann::json gaps = nlohmann::json::array();
        for (const auto& g : r.cpu_gaps) gaps.push_back({{"cpu", g.cpu}, {"end_s", g.end_s}, {"ms", g.ms}});
        std::fflush(stdout);
        out["paced"].push_back({{"label", r.label}, {"rate", rates[k]}, {"achieved_rate", r.achieved_rate}, {"events", r.events},
                                {"latency_p50_ms", ms(0.5)}, {"latency_p99_ms", ms(0.99)}, {"latency_p999_ms", ms(0.999)},
                                {"latency_max_ms", static_cast<double>(r.latency.max_ns()) / 1e6}, {"shed", r.shed}, {"dropped", r.dropped},
                                {"late_slices", r.late_slices}, {"latest_push_ms", r.max_late_ms}, {"rss_kib_per_second", r.rss_kib}, {"shed_and_dropped_by_second", r.shed_so_far}, {"cpu_seconds_by_second", r.cpu_so_far},
                                {"cpus_watched", r.cpus_watched}, {"cpu_gaps", gaps}, {"seconds_shedding", shedding},
                                {"seconds_shedding_with_cpu_gap", shedding_with_gap}, {"model_cpu_ns_per_event_by_second", r.model_ns_per_event},
                                {"model_cpu_ns_per_event_median", slow.median_ns}, {"seconds_model_slow", slow.slow},
                                {"seconds_shedding_with_model_slow", slow.shedding_beside_slow},
                                {"shed_episode_count", r.episode_count}, {"shed_episodes", episodes}});
        if (flags.filter.empty())
          notes.push_back(r.label + ": the model's CPU time per event " + std::to_string(static_cast<int>(slow.median_ns + 0.5)) + " ns (median second); " +
                             std::to_string(slow.slow) + " seconds above " + std::to_string(kSlowFactor).substr(0, 3) + "x that, beside " +
                             std::to_string(slow.shedding_beside_slow) + " of the " + std::to_string(shedding) + " seconds with shedding");
        runs.push_back(std::move(r));
      }
      if (!notes.empty()) std::printf("\n");
      for (const auto& line : notes) std::printf("%s\n", line.c_str());
      const std::string decider = flags.filter.empty() ? "model " + std::filesystem::path(flags.model_path()).filename().string()
                                                       : "filter " + flags.filter;
      write_latency_png(a->histogram, runs,
                        decider + ", overload " + policy + ", " + threads_said + ", " +
                            std::filesystem::path(a->in).filename().string());
      write_results(a->json, out);
      std::printf("\nthe latency histogram written to %s\n", a->histogram.c_str());
      return 0;
    }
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
    write_results(a->json, out);
    std::printf("\n(peak RSS: the process's, during the run; it includes the recording held in memory)\n");
    return 0;
  };
}

}  // namespace evd::app
