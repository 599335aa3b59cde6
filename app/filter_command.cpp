// `evdenoise filter IN OUT --model FILE`: the kept events to OUT, optionally every decision to
// a text file, and a summary.
#include <charconv>
#include <chrono>
#include <cstdio>
#include <deque>
#include <mutex>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include "app/commands.hpp"
#include "app/denoiser_flags.hpp"
#include "app/live_flags.hpp"
#include "app/progress.hpp"
#include "app/reader_flags.hpp"
#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include <evdenoise/denoiser.hpp>
#include "stages/metrics.hpp"

namespace evd::app {
namespace {

// One line per input event: t x y p keep score, and under an overload policy who decided
// (m: the denoiser, s: shed to the fallback filter, d: dropped).
class DecisionLog {
 public:
  DecisionLog(const std::string& path, bool overload_column)
      : file_(std::fopen(path.c_str(), "w")), path_(path), overload_column_(overload_column) {
    if (!file_) throw FormatError(path, 0, "cannot create the decisions file");
    std::fputs(overload_column ? "# t x y p keep score by\n" : "# t x y p keep score\n", file_);
  }
  ~DecisionLog() {
    if (file_) std::fclose(file_);
  }
  void write(std::span<const Event> events, std::span<const Decision> decisions) {
    char line[96];
    for (std::size_t i = 0; i < events.size(); ++i) {
      const Event& e = events[i];
      int n = std::snprintf(line, sizeof line, "%lld %d %d %d %d %.6f", static_cast<long long>(e.t), e.x, e.y, e.p,
                            decisions[i].keep, static_cast<double>(decisions[i].score));
      if (overload_column_) {
        line[n++] = ' ';
        line[n++] = decisions[i].by == kShed ? 's' : decisions[i].by == kDropped ? 'd' : 'm';
      }
      line[n++] = '\n';
      std::fwrite(line, 1, static_cast<std::size_t>(n), file_);
    }
  }

 private:
  std::FILE* file_;
  std::string path_;
  bool overload_column_;
};

}  // namespace

Runner add_filter_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("filter", "denoise a recording: kept events to OUT");
  struct Args {
    std::string in, out, out_format, decisions;
    ReaderFlags reader;
    DenoiserFlags denoiser;
    LiveFlags live;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input event file, - for standard input, or tcp://HOST:PORT (a DV network stream)")->required();
  cmd->add_option("OUT", a->out,
                  "output for the kept events: a file (its extension picks the format), - for standard output, or "
                  "tcp-listen://HOST:PORT")
      ->required();
  cmd->add_option("--to", a->out_format, "output format when OUT has no extension to say it (text, csv, aedat2, aedat4, evt2, dat)");
  cmd->add_option("--decisions", a->decisions, "also write 't x y p keep score' per input event to this file (score: p(real), 0.5 the decision; at an adaptive operating "
                  "point against the stream's cut in force)");
  a->reader.add_to(*cmd);
  a->denoiser.add_to(*cmd);
  a->live.add_to(*cmd);
  return [a]() {
    install_stop_handlers();
    const std::string memory = a->live.lock_memory ? lock_memory_in_ram() : "";
    ReaderOptions ro = a->reader.options();
    ro.stop = &stop_requested();
    auto reader = open_reader(a->in, ro);
    const auto model = a->denoiser.load_model();
    // A network source cannot be held back; a pipe can (its writer waits), as a file can.
    a->denoiser.live_source = endpoint_of(a->in) == Endpoint::tcp_connect;
    // The program may set TBB's global limit for itself: `threads`, and this reading thread
    // beside them when it is a live source's.
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(threads_for_tbb(a->denoiser.config(reader->geometry()))));
    auto denoiser = a->denoiser.make(reader->geometry(), model);
    const bool overload_policy = denoiser->config().overload != Overload::block;
    WriterOptions wo;
    if (!a->out_format.empty()) wo.format = parse_output_format(a->out_format);
    wo.geometry = reader->geometry();
    a->live.apply(wo, reader->live());
    auto writer = open_writer(a->out, wo);
    const bool live_output = endpoint_of(a->out) != Endpoint::file;
    std::unique_ptr<DecisionLog> log;
    if (!a->decisions.empty()) log = std::make_unique<DecisionLog>(a->decisions, overload_policy);
    EventChunk kept;
    // Labels wait here, in input order, for their decisions, which come from pipeline threads.
    std::mutex labels_mutex;
    std::deque<std::uint8_t> pending_labels;
    Confusion confusion;
    denoiser->set_callback([&](std::span<const Event> events, std::span<const Decision> decisions) {
      if (reader->has_labels()) {
        const std::lock_guard lock(labels_mutex);
        for (std::size_t i = 0; i < decisions.size(); ++i) {
          if (decisions[i].valid) confusion.add(pending_labels.front() == kReal, decisions[i].keep != 0);
          pending_labels.pop_front();
        }
      }
      kept.events.clear();
      for (std::size_t i = 0; i < events.size(); ++i)
        if (decisions[i].keep) kept.events.push_back(events[i]);
      writer->write(kept);
      if (live_output) writer->flush();
      if (log) log->write(events, decisions);
    });
    Progress progress("filtering", reader->file_size());
    const auto start = std::chrono::steady_clock::now();
    Pacer pacer(a->live.realtime);
    EventChunk chunk;
    int status = 0;
    try {
      while (!stop_requested() && reader->read(chunk)) {
        if (reader->has_labels()) {
          const std::lock_guard lock(labels_mutex);
          pending_labels.insert(pending_labels.end(), chunk.labels.begin(), chunk.labels.end());
        }
        pacer.pace(chunk.events, [&](std::span<const Event> events) { denoiser->push(events); });
        const DenoiserCounts now = denoiser->counts();
        progress.update(reader->bytes_read(), now.in,
                        overload_policy ? "shed " + std::to_string(now.shed) + " dropped " + std::to_string(now.dropped) : "");
      }
    } catch (const FormatError& e) {
      progress.finish();
      spdlog::error("{}", e.what());
      spdlog::error("the events before the fault were filtered");
      status = 2;
    }
    denoiser->flush();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    writer->close();
    progress.finish();
    if (stop_requested()) spdlog::warn("stopped by a signal: every event read before it was decided and written");
    const DenoiserCounts c = denoiser->counts();
    // With the kept events on standard output, the summary goes to standard error.
    std::FILE* report = a->out == "-" ? stderr : stdout;
    const std::uint64_t invalid = c.invalid + reader->stats().out_of_geometry;
    std::fprintf(report, "events in   %llu\nkept        %llu (%.1f%%)\nremoved     %llu\ninvalid     %llu (outside the geometry; reader %llu, pipeline %llu)\n",
                static_cast<unsigned long long>(c.in + reader->stats().out_of_geometry), static_cast<unsigned long long>(c.kept),
                c.in ? 100.0 * static_cast<double>(c.kept) / static_cast<double>(c.in) : 0.0,
                static_cast<unsigned long long>(c.removed - c.invalid), static_cast<unsigned long long>(invalid),
                static_cast<unsigned long long>(reader->stats().out_of_geometry), static_cast<unsigned long long>(c.invalid));
    std::fprintf(report, "decided by  %s\n", a->denoiser.describe(reader->geometry(), model).c_str());
    if (!memory.empty()) std::fprintf(report, "memory      %s\n", memory.c_str());
    if (overload_policy)
      std::fprintf(report, "overload    %s at %.1f ms: %llu shed (decided by %s), %llu dropped\n",
                   denoiser->config().overload == Overload::shed ? "shed" : "drop", a->denoiser.max_latency_ms,
                   static_cast<unsigned long long>(c.shed), denoiser->config().fallback.c_str(),
                   static_cast<unsigned long long>(c.dropped));
    if (overload_policy && denoiser->shed_episode_count() > 0)
      std::fprintf(report, "shed runs   %llu; the first %s\n", static_cast<unsigned long long>(denoiser->shed_episode_count()),
                   describe(denoiser->shed_episodes().front()).c_str());
    if (reader->has_labels()) {
      const Measures m = measures(confusion);
      std::fprintf(report, "labels      TP %llu  FP %llu  TN %llu  FN %llu: accuracy %s, signal kept (TPR) %s, noise removed (TNR) %s\n",
                  static_cast<unsigned long long>(confusion.tp), static_cast<unsigned long long>(confusion.fp),
                  static_cast<unsigned long long>(confusion.tn), static_cast<unsigned long long>(confusion.fn),
                  percent(m.accuracy).c_str(), percent(m.tpr).c_str(), percent(m.tnr).c_str());
    }
    std::fprintf(report, "wall time   %.3f s\nthroughput  %.3f Mev/s (%s mode, batch %zu, %d threads)\n", seconds,
                seconds > 0 ? static_cast<double>(c.in) / seconds / 1e6 : 0.0,
                denoiser->config().mode == Mode::sequential ? "sequential" : "batch", denoiser->config().batch_size,
                denoiser->config().threads);
    return status;
  };
}

}  // namespace evd::app
