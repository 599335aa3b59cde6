// The streaming denoiser: events in, one decision per event out, in input order.
//
//   source -> shards (sharded index + graph builder, serial each) -> inference (any thread) -> sink
//
// For a noise-calibrated model the source also measures the stream's noise rate and, when the
// calibration has count terms, each event's support counts, per event in stream order before any
// split (stages/noise_rate.hpp, stages/support_counts.hpp); the graphs carry them to inference.
//
// A oneTBB flow graph inside a task arena of `threads` threads, the caller's own included (the
// library never touches global TBB state). In batch mode events travel in chunks of `batch_size` x
// shards (four times that under Overload::block), so that each shard scores its share in batches of
// about (at most) `batch_size`; in sequential mode every event is its own message through the whole
// graph, run on the caller's thread. Decisions and scores are identical for any mode, batch size,
// thread count, shard count and tile width. At most `chunks_in_flight` chunks (by default 32, 128
// under shed and drop) are inside the graph at once (one event in sequential mode): beyond that,
// push() runs graph work on the caller's thread until the graph has drained (under shed and drop
// the chunk is shed instead), so memory stays flat on endless streams.
//
// Overload (batch mode): a live source cannot wait. Under Overload::shed or ::drop a chunk is
// decided at once when the graph is full, or when the oldest undecided chunk has waited three
// quarters of `max_latency` (half of it while anything was shed in the last five budgets: a
// sustained overload, whose tail that level keeps near the budget). A pause of the machine in a
// calm (nothing shed for 50 budgets) is ridden out: once the output has stood still with a
// backlog, or the source has been held up inside push() or late to it, for a quarter of the
// budget, the backlog is left to the model until it is young again, unless it grows older than
// the longest hold plus a budget or 15 budgets pass; the graph then has room for 2^19 events,
// allocated at the start. The events of a pause miss the budget whatever is done; shedding them
// would only shorten the drain (pipeline/shed_rule.hpp). In a calm, while the output delivers
// less than the calm's arrivals and the arrivals have not risen (the host took a CPU and the
// other goes on alone), the level is three budgets, with the pause's room, until the backlog is
// young again. A shed chunk is decided in its place in
// the stream, by the fallback filter (shed) or not at all (drop: keep = 0); its decisions say so
// (Decision::by) and DenoiserCounts counts them. An event's wait counts from its arrival, less
// the time until the push() that brings it that the caller spent outside push() (a source that
// delivered late, a thread the machine did not run: lateness that shedding cannot win back);
// flush() counts as outside. Overload::block (the default) waits, as a file wants.
//
// Threads: under block the caller's thread is one of `threads` (the arena asks for `threads - 1`
// workers, and the caller helps whenever the graph is full). Under shed and drop in batch mode
// the caller is a live source's thread, which mostly waits for its input: the arena asks for
// `threads` workers beside it, so that the model keeps every core while the source sleeps, and
// the caller does no graph work but in flush() (given fewer workers, it helps once the oldest
// undecided chunk has waited a quarter of `max_latency`). TBB grants at most its global limit
// minus one worker (by default the core count minus one); threads_for_tbb() says what limit a
// configuration wants. A program raises the limit itself with tbb::global_control; the library
// never does.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <evdenoise/event.hpp>
#include <evdenoise/model_error.hpp>
#include <evdenoise/latency_histogram.hpp>

namespace evd {

class EventFilter;
class GnnTransformer;  // model/gnn_transformer.hpp, for those who build or inspect models

// Loads a model file (.safetensors, as `evdenoise train` writes it) for Denoiser; throws
// ModelError (<evdenoise/model_error.hpp>) naming the file and what is wrong with it.
std::shared_ptr<const GnnTransformer> load_model(const std::string& path);
// The shipped model's file: share/evdenoise/models/default.safetensors under the prefix this
// library was installed to (found from the binary that holds it), else data/models/ of the source
// tree it was built from. Throws ModelError naming every place it looked.
std::string shipped_model_path();

enum class Mode { batch, sequential };
enum class Overload { block, shed, drop };

struct DenoiserConfig {
  Geometry geometry;
  Mode mode = Mode::batch;
  std::size_t batch_size = 256;
  std::chrono::microseconds deadline{2000};  // a partial chunk older than this is sent (batch mode), even if no push follows
  int threads = 2;      // that run the graph: under block the caller's included, under shed and drop beside it
  int shards = 0;       // 0: one per thread in batch mode, one in sequential mode
  int tile_width = 32;  // columns per tile
  float threshold = -1; // < 0: the model's own
  // A model's hot-pixel memory (stages/hot_pixel_memory.hpp), where its operating point has one.
  bool hot_pixel_memory = true;
  // 0: 32 under block, enough for the caller, which helps the workers until the graph is empty,
  // to leave them a long stretch of work before it does (measured on 2 cores: 16 chunks of 256
  // cost a tenth of the throughput that 32 of 512 give, which 32 of 2048 raise by a sixth). 128
  // under shed and drop, where a full graph sheds: 32 chunks are 3-4 ms of the model's work,
  // which a pause of the machine for a few ms fills at half the load; 128 (about 14 ms) hold more
  // than a pause builds before the backlog's age sheds, and less than the budget at overload,
  // where a deeper graph is a longer wait (docs/speed.md, 2026-12-21); 2^19 events' worth (at
  // least 128) while a pause is ridden out or a slower machine waited for. A value set here is
  // the room always, and nothing is allocated ahead for a pause.
  std::size_t chunks_in_flight = 0;
  Overload overload = Overload::block;
  std::chrono::microseconds max_latency{20000};  // shed and drop: from an event's arrival to its decision
  std::string fallback = "stcf";                 // shed: a filter spec (<evdenoise/event_filter.hpp>)
};

struct DenoiserCounts {
  std::uint64_t in = 0, kept = 0, removed = 0, invalid = 0, clamped = 0;
  std::uint64_t shed = 0, dropped = 0;  // valid events decided by the fallback, or dropped, under overload
  // The model's forward pass on a sample of its batches (the one that holds every 2048th event scored): their thread CPU time and
  // their events. What an event costs the CPU, apart from waits and from the other threads: on a
  // shared host it rises when the host slows the CPU, where more load leaves it as it is.
  std::uint64_t model_cpu_ns_sampled = 0, model_events_sampled = 0;
};

// How a run of shed (or dropped) chunks began (Overload::shed and drop): what the producer saw
// when it relieved the first. A run ends at the next chunk left to the model. For a user who
// asks why a stream shed: a full graph, or the oldest undecided chunk past the level, and what
// held the stream up just before.
struct ShedEpisode {
  enum class Cause : std::uint8_t { graph_full, waited_past_level };
  enum class RideEnd : std::uint8_t { none, drained, too_old, too_long };  // a ride-out of a pause that ended then
  Cause cause = Cause::waited_past_level;
  RideEnd ride_ended = RideEnd::none;
  bool calm = false;                   // nothing shed for 50 budgets before: the level was the whole budget
  bool slowed = false;                 // in the calm, a slower machine waited for (the output behind the arrivals): three budgets
  std::uint64_t first_event = 0;       // the index of the first event shed
  std::int64_t at_ns = 0;              // since the first push()
  std::int64_t oldest_waited_ns = 0;   // the wait of the oldest chunk the model had not decided
  std::int64_t level_ns = 0;           // the wait it was held to
  std::int64_t recent_hold_ns = 0;     // the longest hold-up (output still, source late or inside push()) in the second before
  std::uint32_t chunks_in_graph = 0, chunk_room = 0;
  std::uint64_t chunks = 0, events = 0;  // relieved in this run, so far
};

// One line: when, how many events, and why ("at 5.21 s, 37756 events: the oldest undecided
// chunk had waited 21.3 ms, past the calm's level of 20.0 ms; 40 of 1024 chunks in the graph; the
// longest hold-up lately 26.1 ms").
std::string describe(const ShedEpisode& episode);
// How a ride-out ended, as describe() words it ("" for none).
const char* describe(ShedEpisode::RideEnd end);

// The threads that tbb::global_control::max_allowed_parallelism must allow for `config` to run
// as asked: `threads`, plus the caller's under shed and drop in batch mode.
int threads_for_tbb(const DenoiserConfig& config);

class Denoiser {
 public:
  // Called from a pipeline thread (the caller's own, inside push() or flush(), or a worker), in
  // input order, for consecutive runs of events. It must not call back into the denoiser.
  using Callback = std::function<void(std::span<const Event>, std::span<const Decision>)>;

  Denoiser(std::shared_ptr<const GnnTransformer> model, DenoiserConfig config);
  // A classical filter instead of the model (<evdenoise/event_filter.hpp>): the same API,
  // modes and ordering; the filter runs as one serial node (its state is one per-pixel history).
  Denoiser(std::unique_ptr<EventFilter> filter, DenoiserConfig config);
  ~Denoiser();
  Denoiser(const Denoiser&) = delete;
  Denoiser& operator=(const Denoiser&) = delete;

  // Decisions go to `callback` instead of the pull queue. Set before the first push.
  void set_callback(Callback callback);
  // Feeds events (in time order; a step back is clamped and counted). While the graph is full it
  // works on it before returning (Overload::block). push(), flush() and counts() belong to one
  // producer thread.
  void push(std::span<const Event> events);
  // The same, for events that arrived at `arrived` (a driver's packet time): latencies count
  // from then rather than from the call, and so does the overload budget, less the caller's time
  // outside push() since then.
  void push(std::span<const Event> events, std::chrono::steady_clock::time_point arrived);
  // Sends any partial batch and waits until every pushed event has its decision. The destructor
  // does the same.
  void flush();
  // Moves up to `max` decisions, in input order, into `out` (appending); returns how many. Any
  // one consumer thread may call it while the producer pushes.
  std::size_t pull(std::vector<Decision>& out, std::size_t max = SIZE_MAX);

  // The one-shot form: writes the kept events of [begin, end) to `out`. For a denoiser used only
  // this way (no callback, nothing pushed before).
  template <class InputIt, class OutputIt>
  OutputIt process(InputIt begin, InputIt end, OutputIt out);

  DenoiserCounts counts() const;
  // The runs of shedding so far: the first kShedEpisodesKept of them, and how many there were in
  // all. Any thread may ask.
  static constexpr std::size_t kShedEpisodesKept = 256;
  std::vector<ShedEpisode> shed_episodes() const;
  std::uint64_t shed_episode_count() const;
  const DenoiserConfig& config() const;
  // The time of each event from its arrival (push()) to its decision, while recording is on (benchmarks); as
  // a histogram, so that recording stays cheap. take_latencies() empties it.
  void record_latency(bool on);
  LatencyHistogram take_latencies();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

template <class InputIt, class OutputIt>
OutputIt Denoiser::process(InputIt begin, InputIt end, OutputIt out) {
  std::vector<Event> events(begin, end);
  std::vector<Decision> decisions;
  push(events);
  flush();
  pull(decisions);
  for (std::size_t i = 0; i < events.size() && i < decisions.size(); ++i)
    if (decisions[i].keep) *out++ = events[i];
  return out;
}

}  // namespace evd
