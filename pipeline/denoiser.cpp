#include <evdenoise/denoiser.hpp>

// GCC 12 reports a false -Wstringop-overflow inside the queue's inlined atomics (it assumes a
// null producer that the token rules out).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wstringop-overflow"
#include <concurrentqueue/concurrentqueue.h>
#pragma GCC diagnostic pop
#include <tbb/flow_graph.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <deque>
#include <iterator>
#include <cmath>
#include <optional>
#include <condition_variable>
#include <ctime>
#include <iomanip>
#include <sstream>
#include <mutex>
#include <stop_token>
#include <thread>

#include "model/gnn_transformer.hpp"
#include "pipeline/shed_rule.hpp"
#include "pipeline/time_inside.hpp"
#include "stages/adaptive_threshold.hpp"
#include "stages/hot_pixel_memory.hpp"
#include "stages/work_chunk.hpp"
#include <evdenoise/event_filter.hpp>
#include "stages/shard_stage.hpp"
#include "stages/recycling_pool.hpp"
#include "stages/stream_measures.hpp"

namespace evd {

std::shared_ptr<const GnnTransformer> load_model(const std::string& path) {
  return std::make_shared<const GnnTransformer>(GnnTransformer::load(path));
}

namespace flow = tbb::flow;

namespace {
// Under shed and drop the caller is a live source's thread and stands beside the workers.
bool caller_beside_workers(const DenoiserConfig& c) { return c.overload != Overload::block && c.mode == Mode::batch; }

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
// The calling thread's CPU time (POSIX: the time it ran, not the time it waited).
std::int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
// The graph's room, in events, while a pause of the machine is ridden out (pipeline/shed_rule.hpp):
// the backlog of a pause of about 100 ms at half of two cores' capacity (about 250,000 events),
// with room to spare; 1024 chunks of 512.
constexpr std::size_t kRideOutRoomEvents = std::size_t{1} << 19;
}  // namespace

struct Denoiser::Impl {
  // TBB's global limit counts the threads that may run tasks at once, callers included; asking
  // an arena for more workers than it leaves only draws a warning, so ask for what there is.
  static int available_workers(const DenoiserConfig& c) {
    const auto limit = static_cast<int>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
    const int wanted = threads_for_tbb(c) - 1;
    return std::max(0, std::min(wanted, limit - 1));
  }

  std::shared_ptr<const GnnTransformer> model;  // either the model
  std::unique_ptr<EventFilter> filter;          // or a rule filter, one serial node
  DenoiserConfig config;
  int workers;
  Window window;
  float threshold;
  int shard_count;
  std::vector<std::unique_ptr<ShardStage>> shards;
  // A noise-calibrated model's input, measured here, in stream order before the chunk is split,
  // so that no shard or thread count can change it. Used only by the producer (under `producer`).
  std::unique_ptr<StreamMeter> meter;
  // A model with an adaptive operating point: the producer places the probes (stream order), the
  // serial deliver node decides at the threshold they set (in order, under no lock of its own).
  std::optional<OperatingPointParams> operating_point;
  std::unique_ptr<AdaptiveThreshold> adaptive;
  std::unique_ptr<HotPixelMemory> hot_memory;  // after the cut, in stream order
  std::uint64_t valid_seen = 0;
  std::uint32_t events_to_next_probe = 0;
  std::int64_t last_probe_t = 0;
  bool probed = false;

  tbb::task_arena arena;
  std::unique_ptr<flow::graph> graph;

  std::unique_ptr<flow::broadcast_node<WorkChunkPtr>> entry;
  std::vector<std::unique_ptr<flow::sequencer_node<WorkChunkPtr>>> shard_order;
  std::vector<std::unique_ptr<flow::function_node<WorkChunkPtr, ShardBatchesPtr>>> shard_nodes;
  std::unique_ptr<flow::function_node<ShardBatchesPtr, ShardBatchesPtr>> inference;
  using Collect = flow::multifunction_node<ShardBatchesPtr, std::tuple<WorkChunkPtr>>;
  std::unique_ptr<Collect> collect;
  std::unique_ptr<flow::function_node<WorkChunkPtr, WorkChunkPtr>> filter_node;
  std::unique_ptr<flow::sequencer_node<WorkChunkPtr>> output_order;
  std::unique_ptr<flow::function_node<WorkChunkPtr>> deliver;


  // Producer side (the caller's thread).
  std::mutex producer;  // held by push(), flush() and the deadline watch
  WorkChunkPtr pending;
  // Chunks come back when the last stage lets go of them; in steady state none is allocated.
  std::shared_ptr<RecyclingPool<WorkChunk>> chunk_pool = RecyclingPool<WorkChunk>::make();
  std::chrono::steady_clock::time_point pending_since;
  std::uint64_t next_chunk = 0;
  std::uint64_t next_shard_chunk = 0;
  std::uint64_t next_event = 0;
  std::int64_t last_t = std::numeric_limits<std::int64_t>::min();
  std::uint64_t clamped = 0, invalid = 0;

  std::atomic<std::size_t> in_flight{0};  // chunks inside the graph

  // Overload (shed, drop): the fallback filter sees every event, so that its history is whole
  // when it has to decide; the producer keeps, for each chunk the model still has, when its
  // budget began.
  std::unique_ptr<EventFilter> fallback;
  std::vector<Decision> fallback_scratch;
  struct Undecided {
    std::uint64_t seq;
    std::int64_t budget_from_ns;  // the moment its budget runs from
  };
  std::deque<Undecided> undecided;
  // The caller's time inside push(): a chunk's budget runs from its arrival plus the time since
  // then that the caller spent elsewhere (see time_inside.hpp), so that only the denoiser's own
  // backlog sheds.
  TimeInside caller_inside;
  ShedRule shed_rule{0};  // on the budget once the config is known
  std::int64_t push_entered_ns = 0;  // while the producer is inside push(): when it entered
  std::atomic<std::uint64_t> next_delivered{0};  // every chunk below this seq has been delivered
  // Under shed and drop: when a chunk last went out, and the longest wait between two since the
  // producer last looked (a stop it did not see while it lasted: its own thread's).
  std::atomic<std::int64_t> last_delivered_ns{0}, output_gap_ns{0};
  std::int64_t pending_budget_from_ns = 0;
  // What the producer saw when it last asked whether to shed, for the ShedEpisode a relieved
  // chunk may begin; the runs of shedding so far.
  struct Look {
    bool full = false;
    std::int64_t at_ns = 0, age_ns = 0;
    std::size_t in_flight = 0, room = 0;
  } last_look;
  std::int64_t first_push_ns = -1;
  struct {
    std::int64_t ns = 0, at_ns = 0;
  } recent_hold;  // the longest hold-up seen within about the last second
  std::vector<ShedEpisode> episodes;
  std::uint64_t episode_count = 0;
  bool episode_open = false;
  // Events arrived and delivered so far, sampled every twentieth of a budget over the last calm's
  // length and a budget: whether the machine is slower than in the calm (pipeline/shed_rule.hpp).
  struct Flow {
    std::int64_t at_ns;
    std::uint64_t arrived, delivered;
  };
  std::deque<Flow> flow;
  // Written by submit() (the producer's or the deadline watch's), read by counts() at any time.
  std::atomic<std::uint64_t> shed{0}, dropped{0};

  Callback callback;
  moodycamel::ConcurrentQueue<Decision> decisions;
  // The queue is FIFO per producer only; `deliver` runs on any worker, so all its enqueues go
  // through one token (used serially, by the serial node) to keep the input order.
  moodycamel::ProducerToken deliver_token{decisions};
  std::atomic<std::uint64_t> kept{0}, removed{0}, delivered{0};
  // The forward pass's CPU time on the batch that holds every kTimeEvery-th event: the thread's
  // CPU clock is a system call on this VM (about 2.5 us), which in sequential mode, timed per
  // batch, would have been an event's whole latency.
  static constexpr std::uint64_t kTimeEvery = 2048;
  std::atomic<std::uint64_t> events_scored{0}, model_cpu_ns_sampled{0}, model_events_sampled{0};
  std::atomic<bool> recording{false};
  std::mutex latency_mutex;
  LatencyHistogram latencies;

  Impl(std::shared_ptr<const GnnTransformer> m, std::unique_ptr<EventFilter> f, DenoiserConfig c)
      // The arena keeps a slot for the caller, which pushes and helps run the graph when it is
      // full (or, beside fewer workers than it asked for, when the backlog gets old).
      : model(std::move(m)), filter(std::move(f)), config(c), workers(available_workers(c)), arena(workers + 1, 1) {
    if (!config.geometry.known()) throw std::invalid_argument("Denoiser needs the sensor geometry");
    if (!model && !filter) throw std::invalid_argument("Denoiser needs a model or a filter");
    if (config.batch_size == 0) config.batch_size = 1;
    if (filter) {
      // A rule filter's state is one per-pixel history read in stream order: one serial node.
      shard_count = 1;
    } else {
      const ModelSpec& spec = model->spec();
      window = {spec.L, spec.T_us, spec.N_max};
      threshold = config.threshold >= 0 ? config.threshold : spec.threshold;
      // One event at a time has nothing to split: sequential mode defaults to a single shard.
      shard_count = config.shards > 0 ? config.shards : config.mode == Mode::sequential ? 1 : std::max(1, config.threads);
      const ShardLayout layout{shard_count, std::max(1, config.tile_width)};
      const std::size_t graph_batch = config.mode == Mode::sequential ? 1 : config.batch_size;
      for (int s = 0; s < shard_count; ++s)
        shards.push_back(std::make_unique<ShardStage>(config.geometry, window, layout, s, graph_batch));
      if (spec.measures().any()) meter = std::make_unique<StreamMeter>(config.geometry, spec.measures());
      // A threshold the caller sets is a fixed one.
      if (spec.operating_point && config.threshold < 0) {
        operating_point = spec.operating_point;
        const float p = std::clamp(threshold, 1e-6f, 1.f - 1e-6f);
        adaptive = std::make_unique<AdaptiveThreshold>(*operating_point, std::log(p / (1.f - p)));
        if (operating_point->hot_memory.on() && config.hot_pixel_memory)
          hot_memory = std::make_unique<HotPixelMemory>(config.geometry, operating_point->hot_memory);
      }
    }
    if (config.overload == Overload::shed) fallback = make_filter(config.fallback, config.geometry);
    shed_rule = ShedRule(budget_ns());
    arena.execute([&] { build_graph(); });
    if (config.overload != Overload::block && config.mode == Mode::batch && workers > 0 && config.chunks_in_flight == 0) make_room_for_a_pause();
    if (config.mode == Mode::batch && config.batch_size > 1)
      deadline_watch = std::jthread([this](std::stop_token stop) { watch_deadline(stop); });
  }

  void build_graph() {
    graph = std::make_unique<flow::graph>();
    entry = std::make_unique<flow::broadcast_node<WorkChunkPtr>>(*graph);
    const auto by_seq = [](const WorkChunkPtr& c) { return static_cast<std::size_t>(c->seq); };
    // The shards see every chunk but those decided early under overload: their own numbering.
    const auto by_shard_seq = [](const WorkChunkPtr& c) { return static_cast<std::size_t>(c->shard_seq); };
    output_order = std::make_unique<flow::sequencer_node<WorkChunkPtr>>(*graph, by_seq);
    deliver = std::make_unique<flow::function_node<WorkChunkPtr>>(*graph, flow::serial, [this](const WorkChunkPtr& c) { finish(c); });
    flow::make_edge(*output_order, *deliver);
    if (filter) {
      shard_order.push_back(std::make_unique<flow::sequencer_node<WorkChunkPtr>>(*graph, by_shard_seq));
      filter_node = std::make_unique<flow::function_node<WorkChunkPtr, WorkChunkPtr>>(*graph, flow::serial, [this](const WorkChunkPtr& c) {
        filter->decide(c->events, c->decisions);
        return c;
      });
      flow::make_edge(*entry, *shard_order.back());
      flow::make_edge(*shard_order.back(), *filter_node);
      flow::make_edge(*filter_node, *output_order);
      return;
    }
    inference = std::make_unique<flow::function_node<ShardBatchesPtr, ShardBatchesPtr>>(
        *graph, flow::unlimited, [this](ShardBatchesPtr part) {
          for (auto& batch : part->filled()) {
            std::vector<float>& p = batch.scores;
            p.resize(batch.graphs.size);
            // At an adaptive operating point the in-order node decides from the logits.
            // Timed: the batch that holds every kTimeEvery-th event scored.
            const std::uint64_t before = events_scored.fetch_add(batch.graphs.size, std::memory_order_relaxed);
            const bool timed = before % kTimeEvery == 0 || before / kTimeEvery != (before + batch.graphs.size - 1) / kTimeEvery;
            const std::int64_t cpu_from = timed ? thread_cpu_ns() : 0;
            model->score(batch.graphs, p.data(), nullptr, adaptive != nullptr);
            if (timed) {
              model_cpu_ns_sampled.fetch_add(static_cast<std::uint64_t>(thread_cpu_ns() - cpu_from), std::memory_order_relaxed);
              model_events_sampled.fetch_add(batch.graphs.size, std::memory_order_relaxed);
            }
            for (std::size_t j = 0; j < batch.index.size(); ++j) {
              const std::uint32_t at = batch.index[j];
              if (at & ShardBatches::kProbe) {
                part->chunk->probe_scores[at & ~ShardBatches::kProbe] = p[j];
                continue;
              }
              Decision& d = part->chunk->decisions[at];
              d.score = p[j];
              d.keep = !adaptive && p[j] >= threshold;  // at an adaptive operating point: decided in order
            }
          }
          return part;
        });
    for (int s = 0; s < shard_count; ++s) {
      shard_order.push_back(std::make_unique<flow::sequencer_node<WorkChunkPtr>>(*graph, by_shard_seq));
      ShardStage* stage = shards[static_cast<std::size_t>(s)].get();
      shard_nodes.push_back(std::make_unique<flow::function_node<WorkChunkPtr, ShardBatchesPtr>>(
          *graph, flow::serial, [stage](const WorkChunkPtr& c) { return stage->process(c); }));
      flow::make_edge(*entry, *shard_order.back());
      flow::make_edge(*shard_order.back(), *shard_nodes.back());
      flow::make_edge(*shard_nodes.back(), *inference);
    }
    // A chunk is complete when every shard's part has been scored; only then does it go on.
    collect = std::make_unique<Collect>(*graph, flow::serial, [this](const ShardBatchesPtr& part, Collect::output_ports_type& ports) {
      // The part goes back to its shard's pool with nothing of the chunk, which may then come back to its own.
      WorkChunkPtr chunk = std::move(part->chunk);
      if (++chunk->parts_scored < shard_count) return;
      std::get<0>(ports).try_put(chunk);
    });
    flow::make_edge(*inference, *collect);
    flow::make_edge(flow::output_port<0>(*collect), *output_order);
  }

  // The chunk's decisions at the stream's operating point, its probes counted where they fall;
  // inference left the events' and probes' logits in their scores.
  void decide_adaptively(WorkChunk& c) {
    const std::size_t n = c.events.size();
    std::size_t from = 0;
    for (std::size_t j = 0; j <= c.probes.size(); ++j) {
      // The events before probe j, then probe j.
      const std::size_t to = j < c.probes.size() ? std::min<std::size_t>(c.probes[j].before, n) : n;
      for (std::size_t i = from; i < to; ++i) {
        Decision& d = c.decisions[i];
        if (!d.valid) continue;
        const float z = d.score, cut = adaptive->cut();
        d.keep = adaptive->decide(z, [&c, i] { return c.events[i].t; });
        // The score whose 0.5 is the decision: p(real) against this stream's operating point.
        d.score = 1.f / (1.f + std::exp(cut - std::clamp(z, -AdaptiveThreshold::kLogitRange, AdaptiveThreshold::kLogitRange)));
      }
      if (j < c.probes.size()) adaptive->probe(c.probe_scores[j], c.probes[j].weight_us);
      from = to;
    }
    // The memory's own pass, in a loop of its own: the pixels' cells are random reads, which a
    // short loop keeps many of under way at once.
    if (hot_memory)
      for (std::size_t i = 0; i < n; ++i) {
        Decision& d = c.decisions[i];
        if (d.valid && !hot_memory->decide(c.events[i], d.keep) && d.keep) {
          // Removed for its pixel: below every kept event, in the order of the model's scores.
          d.keep = false;
          d.score *= 0.5f;
        }
      }
  }

  void finish(const WorkChunkPtr& c) {
    if (adaptive && !c->decided_early) decide_adaptively(*c);
    std::uint64_t k = 0;
    for (const Decision& d : c->decisions) k += d.keep;
    kept += k;
    removed += c->decisions.size() - k;
    if (recording) {
      const std::int64_t t = now_ns();
      std::lock_guard lock(latency_mutex);
      for (const auto& run : c->entered) latencies.add(t - run.ns, run.events);
    }
    if (callback) callback(c->events, c->decisions);
    else decisions.enqueue_bulk(deliver_token, c->decisions.begin(), c->decisions.size());
    delivered += c->decisions.size();
    if (config.overload != Overload::block) {
      const std::int64_t t = now_ns();
      const std::int64_t gap = t - last_delivered_ns.exchange(t, std::memory_order_relaxed);
      std::int64_t longest = output_gap_ns.load(std::memory_order_relaxed);
      while (gap > longest && !output_gap_ns.compare_exchange_weak(longest, gap, std::memory_order_relaxed)) {
      }
    }
    next_delivered.store(c->seq + 1, std::memory_order_release);
    --in_flight;
  }

  std::size_t limit() const {
    if (config.chunks_in_flight > 0) return config.chunks_in_flight;
    if (config.overload == Overload::block) return 32;
    return shed_rule.riding_out() || shed_rule.waiting_for_slower() ? ride_out_room() : 128;
  }
  // Each shard takes its share of a chunk in batches of batch_size. Under block a chunk holds
  // kBatchesPerShardUnderBlock of them: fewer, larger messages through the graph (end to end 1.16x
  // the throughput of one each, docs/speed.md). Under shed and drop a chunk is the unit that is
  // shed, and the rule's levels and room were measured with one batch per shard.
  static constexpr std::size_t kBatchesPerShardUnderBlock = 4;
  std::size_t events_per_chunk() const {
    if (config.mode == Mode::sequential) return 1;
    const std::size_t batches = config.overload == Overload::block ? kBatchesPerShardUnderBlock : 1;
    return batches * config.batch_size * static_cast<std::size_t>(shard_count);
  }
  std::size_t ride_out_room() const { return std::max<std::size_t>(128, kRideOutRoomEvents / events_per_chunk()); }

  // Under shed and drop the chunks a pause's backlog needs are made at the start, so that a pause
  // later in the stream does not raise the memory (it stays flat on endless streams).
  void make_room_for_a_pause() {
    std::vector<WorkChunkPtr> room;
    const std::size_t n = events_per_chunk();
    for (std::size_t i = 0; i < ride_out_room(); ++i) {
      WorkChunkPtr c = chunk_pool->take();
      c->events.resize(n);
      c->decisions.resize(n);
      if (meter) meter->make_room(c->measures, n);
      c->clear();
      room.push_back(std::move(c));
    }
  }  // back to the pool
  std::int64_t budget_ns() const { return std::chrono::duration_cast<std::chrono::nanoseconds>(config.max_latency).count(); }

  // How long the oldest chunk the model has not decided has used of its budget at `now`; 0 when none is.
  std::int64_t backlog_age_ns(std::int64_t now) {
    const std::uint64_t done = next_delivered.load(std::memory_order_acquire);
    while (!undecided.empty() && undecided.front().seq < done) undecided.pop_front();
    return undecided.empty() ? 0 : now - undecided.front().budget_from_ns;
  }
  // Whether a chunk submitted now is shed: the graph is full, or the oldest chunk the model has
  // not decided has waited as long as the shed rule allows (pipeline/shed_rule.hpp). (Not its own
  // wait: with nothing ahead of it the model decides it in well under a millisecond, and on two
  // cores shared with two workers that wait is mostly the caller preempted inside push().)
  bool overloaded() {
    const std::int64_t now = now_ns();
    const std::int64_t age = backlog_age_ns(now);
    // How long the output has stood still with a backlog (now, or since the last look): a stopped
    // thread anywhere in the graph, in a body or between them, holds it up; a busy graph delivers
    // a chunk every fraction of a millisecond.
    const std::int64_t still = std::max(now - last_delivered_ns.load(std::memory_order_relaxed), output_gap_ns.exchange(0, std::memory_order_relaxed));
    const std::int64_t output_still = std::min(age, still);
    // And how long the producer has been inside this push(), waiting for the lock included: a
    // source the machine stops there (or a deadline watch it stops while holding the lock) holds
    // its chunk as a stopped worker does.
    const std::int64_t in_push = push_entered_ns > 0 ? now - push_entered_ns : 0;
    note_hold(std::max(in_push, output_still), now);
    shed_rule.machine(machine_slowed(now), age, now);
    last_look = {in_flight >= limit(), now, age, in_flight, limit()};
    const bool over = last_look.full || shed_rule.sheds(age, now);
    if (over) shed_rule.shed_at(now);
    return over;
  }
  // The output over the last budget delivered less than nine tenths of what arrived through the
  // second before it, and the arrivals over the last budget were not above 1.1 times that: the
  // machine is doing less, the stream is not asking more.
  bool machine_slowed(std::int64_t now) {
    const std::int64_t budget = budget_ns(), calm = ShedRule::kCalmInBudgets * budget;
    const Flow here{now, next_event, delivered.load(std::memory_order_relaxed)};
    if (flow.empty() || now - flow.back().at_ns >= budget / 20) flow.push_back(here);
    while (flow.size() > 2 && flow[1].at_ns <= now - calm - budget) flow.pop_front();
    const Flow& from = flow.front();
    if (from.at_ns > now - calm) return false;  // not a calm's length watched yet
    auto r = flow.rbegin();
    while (r != flow.rend() && r->at_ns > now - budget) ++r;
    if (r == flow.rend() || r->at_ns <= from.at_ns) return false;
    const double calm_rate = static_cast<double>(r->arrived - from.arrived) / static_cast<double>(r->at_ns - from.at_ns);
    const double span = static_cast<double>(now - r->at_ns);
    const double arriving = static_cast<double>(here.arrived - r->arrived) / span, delivering = static_cast<double>(here.delivered - r->delivered) / span;
    return delivering < 0.9 * calm_rate && arriving <= 1.1 * calm_rate;
  }
  void note_hold(std::int64_t for_ns, std::int64_t now) {
    shed_rule.held_up(for_ns, now);
    if (for_ns >= recent_hold.ns || now - recent_hold.at_ns > 1'000'000'000) recent_hold = {for_ns, now};
  }
  // A relieved chunk begins a run of shedding or extends the open one; a chunk left to the model ends it.
  void count_episode(const WorkChunk& c, bool relieved) {
    if (!relieved) {
      episode_open = false;
      return;
    }
    if (!episode_open) {
      episode_open = true;
      if (episode_count++ < Denoiser::kShedEpisodesKept) episodes.push_back(begin_episode(c));
    }
    if (episode_count > episodes.size()) return;  // a run beyond those kept
    ShedEpisode& e = episodes.back();
    ++e.chunks;
    for (const Decision& d : c.decisions) e.events += d.valid;
  }
  ShedEpisode begin_episode(const WorkChunk& c) const {
    ShedEpisode e;
    if (last_look.full) {
      e.cause = ShedEpisode::Cause::graph_full;
    } else {
      const ShedRule::Verdict& v = shed_rule.last_verdict();
      e.ride_ended = v.ride_ended;
      e.calm = v.calm;
      e.slowed = v.slowed;
      e.level_ns = v.level_ns;
    }
    e.first_event = c.first_event;
    e.at_ns = last_look.at_ns - first_push_ns;
    e.oldest_waited_ns = last_look.age_ns;
    e.recent_hold_ns = recent_hold.ns;
    e.chunks_in_graph = static_cast<std::uint32_t>(last_look.in_flight);
    e.chunk_room = static_cast<std::uint32_t>(last_look.room);
    return e;
  }

  // Decides the chunk without the model and sends it to the output, in its place.
  void relieve(const WorkChunkPtr& c) {
    for (Decision& d : c->decisions) {
      if (!d.valid) continue;
      if (config.overload == Overload::drop) {
        d.keep = 0;
        d.score = 0.f;
        d.by = kDropped;
        ++dropped;
      } else {
        d.by = kShed;
        ++shed;
      }
    }
    c->decided_early = true;
    ++in_flight;
    graph->reserve_wait();
    arena.enqueue([this, c] {
      output_order->try_put(c);
      graph->release_wait();
    });
  }

  void submit() {
    if (!pending || pending->events.empty()) return;
    WorkChunkPtr c = std::move(pending);
    pending.reset();
    if (config.overload != Overload::block && config.mode == Mode::batch && workers > 0) {
      const bool relieved = overloaded();
      count_episode(*c, relieved);
      if (fallback) {
        if (relieved) {
          fallback->decide(c->events, c->decisions);
        } else {
          fallback_scratch.resize(c->events.size());
          fallback->decide(c->events, fallback_scratch);
        }
      }
      if (relieved) {
        relieve(c);
        return;
      }
      undecided.push_back({c->seq, pending_budget_from_ns});
      // Beside as many workers as it asked for, the caller's help would only oversubscribe the
      // cores and keep it from its input. Beside fewer (TBB's limit not raised), it helps once the
      // backlog is a quarter of the budget old: the drain it joins keeps both threads busy.
      if (workers < std::max(1, config.threads) && backlog_age_ns(now_ns()) > budget_ns() / 4) arena.execute([&] { graph->wait_for_all(); });
    }
    c->shard_seq = next_shard_chunk++;
    if (operating_point) place_probes(*c);
    if (meter) meter->measure(c->events, c->probes, c->measures, c->probe_measures);
    // Sequential mode runs each event through the graph on this thread, with nothing to hand
    // off; so does a denoiser with no worker threads.
    if (config.mode == Mode::sequential || workers == 0) {
      ++in_flight;
      arena.execute([&] {
        entry->try_put(c);
        graph->wait_for_all();
      });
      return;
    }
    // A full graph: the caller's thread joins the workers until it has drained, rather than
    // sleep (memory stays bounded, and no core idles while the caller waits).
    if (in_flight >= limit()) arena.execute([&] { graph->wait_for_all(); });
    ++in_flight;
    // Enqueued rather than executed, so the caller goes back to its input at once; the
    // reservation keeps wait_for_all() from returning before the chunk is in the graph.
    graph->reserve_wait();
    arena.enqueue([this, c] {
      entry->try_put(c);
      graph->release_wait();
    });
  }

  // A probe before every probe_every-th valid event, placed by its position in the stream.
  void place_probes(WorkChunk& c) {
    for (std::size_t i = 0; i < c.events.size(); ++i) {
      if (!c.decisions[i].valid) continue;
      const std::uint64_t position = valid_seen++;
      if (events_to_next_probe > 0) {  // a countdown, not position % probe_every: a division per event showed in profiles
        --events_to_next_probe;
        continue;
      }
      events_to_next_probe = operating_point->probe_every - 1;
      const std::int64_t t = c.events[i].t;
      const float weight = probed ? static_cast<float>(t - last_probe_t) : 0.f;
      c.probes.push_back({probe_at(position, t, config.geometry), static_cast<std::uint32_t>(i), weight});
      last_probe_t = t;
      probed = true;
    }
    c.probe_scores.assign(c.probes.size(), 0.f);
  }

  // `arrived_ns` < 0: the events arrive now.
  void push(std::span<const Event> events, std::int64_t arrived_ns) {
    const std::int64_t entered_call = now_ns();
    std::lock_guard lock(producer);
    push_entered_ns = entered_call;
    const bool given = arrived_ns >= 0;
    if (!given) arrived_ns = entered_call;
    const bool budgeted = config.overload != Overload::block;
    const std::int64_t budget_from =
        budgeted && arrived_ns < entered_call ? entered_call - caller_inside.inside(arrived_ns, entered_call) : arrived_ns;
    struct RecordCall {
      Impl& self;
      std::int64_t entered;
      bool on;
      ~RecordCall() {
        self.push_entered_ns = 0;
        if (on) self.caller_inside.record(entered, now_ns());
      }
    } record_call{*this, entered_call, budgeted};
    // A source that comes late, its thread stopped outside push(), brings the pause's events at once.
    if (budgeted) {
      if (first_push_ns < 0) first_push_ns = entered_call;
      note_hold(budget_from - arrived_ns, entered_call);
    }
    const std::size_t chunk_size = events_per_chunk();
    const bool timing = recording;
    // Events handed over together enter the pipeline together; those after a submit() (which
    // may have waited for room) enter when it returns.
    std::int64_t entered = timing ? arrived_ns : 0;
    for (const Event& in : events) {
      if (!pending) {
        pending = chunk_pool->take();
        pending->clear();
        pending->seq = next_chunk++;
        pending->first_event = next_event;
        pending->events.reserve(chunk_size);
        pending->decisions.reserve(chunk_size);
        pending_since = std::chrono::steady_clock::now();
        pending_budget_from_ns = budget_from;
      }
      Event e = in;
      Decision d;
      if (!config.geometry.contains(e.x, e.y)) {
        d.valid = 0;
        ++invalid;
      } else if (e.t < last_t) {
        e.t = last_t;
        ++clamped;
      } else {
        last_t = e.t;
      }
      pending->events.push_back(e);
      pending->decisions.push_back(d);
      if (timing) {
        auto& runs = pending->entered;
        if (runs.empty() || runs.back().ns != entered) runs.push_back({entered, 0});
        ++runs.back().events;
      }
      ++next_event;
      if (pending->events.size() >= chunk_size) {
        submit();
        // Events the call brought with it after a wait for room entered when it ended, unless
        // their arrival was given.
        if (timing && !given) entered = now_ns();
      }
    }
    if (pending && std::chrono::steady_clock::now() - pending_since >= config.deadline) submit();
  }

  void flush() {
    {
      std::lock_guard lock(producer);
      submit();
    }
    arena.execute([&] { graph->wait_for_all(); });
  }

  // A source that goes quiet must not leave its partial batch waiting for the next push: this
  // thread sends a batch whose oldest event has waited `deadline`. It only sleeps otherwise.
  void watch_deadline(std::stop_token stop) {
    std::mutex m;
    std::condition_variable_any tick;
    const auto period = std::max<std::chrono::microseconds>(config.deadline / 2, std::chrono::microseconds(100));
    std::unique_lock sleep(m);
    while (!tick.wait_for(sleep, stop, period, [&] { return stop.stop_requested(); })) {
      std::lock_guard lock(producer);
      if (pending && std::chrono::steady_clock::now() - pending_since >= config.deadline) submit();
    }
  }
  std::jthread deadline_watch;  // last member: stopped and joined before the rest goes
};

int threads_for_tbb(const DenoiserConfig& config) {
  const int threads = std::max(1, config.threads);
  return caller_beside_workers(config) ? threads + 1 : threads;
}

Denoiser::Denoiser(std::shared_ptr<const GnnTransformer> model, DenoiserConfig config)
    : impl_(std::make_unique<Impl>(std::move(model), nullptr, config)) {}
Denoiser::Denoiser(std::unique_ptr<EventFilter> filter, DenoiserConfig config)
    : impl_(std::make_unique<Impl>(nullptr, std::move(filter), config)) {}

Denoiser::~Denoiser() {
  if (impl_) impl_->flush();  // a partial batch still gets its decisions
}

void Denoiser::set_callback(Callback callback) { impl_->callback = std::move(callback); }
void Denoiser::push(std::span<const Event> events) { impl_->push(events, -1); }
void Denoiser::push(std::span<const Event> events, std::chrono::steady_clock::time_point arrived) {
  impl_->push(events, std::chrono::duration_cast<std::chrono::nanoseconds>(arrived.time_since_epoch()).count());
}
void Denoiser::flush() { impl_->flush(); }

std::size_t Denoiser::pull(std::vector<Decision>& out, std::size_t max) {
  // Straight into `out`: a buffer of Decisions on the stack is initialised on every call, which
  // took a third of a paced source's thread (it pulls after every slice).
  std::size_t got = 0;
  while (got < max) {
    const std::size_t n = impl_->decisions.try_dequeue_bulk(std::back_inserter(out), max - got);
    if (n == 0) break;
    got += n;
  }
  return got;
}

DenoiserCounts Denoiser::counts() const {
  DenoiserCounts c;
  c.in = impl_->next_event;
  c.kept = impl_->kept;
  c.removed = impl_->removed;
  c.invalid = impl_->invalid;
  c.clamped = impl_->clamped;
  c.shed = impl_->shed;
  c.dropped = impl_->dropped;
  c.model_cpu_ns_sampled = impl_->model_cpu_ns_sampled.load(std::memory_order_relaxed);
  c.model_events_sampled = impl_->model_events_sampled.load(std::memory_order_relaxed);
  return c;
}

const char* describe(ShedEpisode::RideEnd end) {
  switch (end) {
    case ShedEpisode::RideEnd::none: return "";
    case ShedEpisode::RideEnd::drained: return "just after a ride-out of a pause";
    case ShedEpisode::RideEnd::too_old: return "as a ride-out of a pause ended (the backlog grew older than its hold plus a budget)";
    case ShedEpisode::RideEnd::too_long: return "as a ride-out of a pause ended (15 budgets)";
  }
  return "";
}

std::string describe(const ShedEpisode& e) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1);
  const auto ms = [](std::int64_t ns) { return static_cast<double>(ns) / 1e6; };
  out << "at " << std::setprecision(2) << static_cast<double>(e.at_ns) / 1e9 << std::setprecision(1) << " s, " << e.events << " events (from event "
      << e.first_event << "): ";
  if (e.cause == ShedEpisode::Cause::graph_full) {
    out << "the graph was full (" << e.chunks_in_graph << " of " << e.chunk_room << " chunks; the oldest undecided had waited " << ms(e.oldest_waited_ns) << " ms)";
  } else {
    out << "the oldest undecided chunk had waited " << ms(e.oldest_waited_ns) << " ms, past the " << (e.slowed ? "slower machine's " : e.calm ? "calm's " : "") << "level of "
        << ms(e.level_ns) << " ms";
    if (e.ride_ended != ShedEpisode::RideEnd::none) out << ", " << describe(e.ride_ended);
    out << "; " << e.chunks_in_graph << " of " << e.chunk_room << " chunks in the graph";
  }
  out << "; the longest hold-up lately " << ms(e.recent_hold_ns) << " ms";
  return out.str();
}

// Copies under the producer's lock: the deadline watch may submit (and shed) while the producer asks.
std::vector<ShedEpisode> Denoiser::shed_episodes() const {
  std::lock_guard lock(impl_->producer);
  return impl_->episodes;
}
std::uint64_t Denoiser::shed_episode_count() const {
  std::lock_guard lock(impl_->producer);
  return impl_->episode_count;
}
const DenoiserConfig& Denoiser::config() const { return impl_->config; }
void Denoiser::record_latency(bool on) { impl_->recording = on; }
LatencyHistogram Denoiser::take_latencies() {
  std::lock_guard lock(impl_->latency_mutex);
  return std::exchange(impl_->latencies, {});
}

}  // namespace evd
