// The streaming denoiser's invariants (SYSTEM.md): every event gets exactly one decision, in
// input order; decisions and scores are bitwise identical for both modes, batch sizes 1..4096,
// 1 and 2 threads, every shard count and tile width, and equal to a single-threaded brute-force
// reference; and the golden stream's p_real through the whole pipeline.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <thread>

#include <numeric>
#include <set>

#include <evdenoise/reader.hpp>
#include <evdenoise/denoiser.hpp>
#include "stages/adaptive_threshold.hpp"
#include "stages/hot_pixel_memory.hpp"
#include "stages/graph_sampling.hpp"
#include "stages/noise_rate.hpp"
#include "stages/support_counts.hpp"
#include <evdenoise/event_filter.hpp>
#include "stages/graph_builder.hpp"
#include "tests/stages/brute_force.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

std::vector<float> reference_scores(const GnnTransformer& model, const std::vector<Event>& events) {
  const Window w{model.spec().L, model.spec().T_us, model.spec().N_max};
  std::vector<float> out(events.size());
  for (std::size_t i = 0; i < events.size(); ++i) {
    GraphBatch b;
    b.reset(w.N_max, 1);
    GraphBuilder(w).append(b, events[i], test::brute_force_neighbours(events, i, w));
    model.score(b, &out[i]);
  }
  return out;
}

std::vector<Decision> run(const std::shared_ptr<const GnnTransformer>& model, const std::vector<Event>& events, DenoiserConfig c,
                          std::size_t push_size) {
  Denoiser d(model, c);
  std::vector<Decision> out;
  for (std::size_t i = 0; i < events.size(); i += push_size)
    d.push(std::span<const Event>(events.data() + i, std::min(push_size, events.size() - i)));
  d.flush();
  d.pull(out);
  const auto counts = d.counts();
  EXPECT_EQ(counts.in, events.size());
  EXPECT_EQ(counts.kept + counts.removed, events.size());
  return out;
}

// Runs `model` over `events` in several modes, batch sizes, thread and shard counts; every
// score must be `expected`'s, bit for bit, and with `keeps` every decision too.
void expect_scores_for_every_setting(const std::shared_ptr<const GnnTransformer>& model, const std::vector<Event>& events, const Geometry& g,
                                     const std::vector<float>& expected, const std::vector<std::uint8_t>* keeps = nullptr) {
  for (const auto& [mode, batch, threads, shards] : {std::tuple{Mode::batch, std::size_t{256}, 2, 0}, std::tuple{Mode::batch, std::size_t{5}, 2, 3},
                                                     std::tuple{Mode::batch, std::size_t{1}, 1, 1}, std::tuple{Mode::sequential, std::size_t{1}, 1, 1}}) {
    DenoiserConfig c;
    c.geometry = g;
    c.mode = mode;
    c.batch_size = batch;
    c.threads = threads;
    c.shards = shards;
    c.tile_width = 8;
    const auto decisions = run(model, events, c, 97);
    ASSERT_EQ(decisions.size(), events.size());
    for (std::size_t i = 0; i < events.size(); ++i) {
      ASSERT_EQ(decisions[i].score, expected[i]) << "batch " << batch << " threads " << threads << " shards " << shards << " event " << i;
      if (keeps) {
        ASSERT_EQ(decisions[i].keep, (*keeps)[i]) << "batch " << batch << " threads " << threads << " shards " << shards << " event " << i;
      }
    }
  }
}

TEST(Denoiser, IdenticalForEveryModeBatchThreadShardAndTile) {
  const Geometry g{48, 32};
  const auto events = test::crowded_stream(g, 2500, 21);
  ModelSpec spec;
  spec.T_us = 4000;  // dense graphs on this short stream
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(spec, 4));
  const auto reference = reference_scores(*model, events);
  struct Setting {
    Mode mode;
    std::size_t batch;
    int threads, shards, tile;
    std::size_t in_flight = 64;
  };
  for (const Setting s : {Setting{Mode::batch, 256, 2, 0, 32}, Setting{Mode::batch, 1, 1, 1, 32}, Setting{Mode::batch, 7, 2, 3, 8},
                          Setting{Mode::batch, 4096, 2, 7, 16}, Setting{Mode::batch, 64, 1, 2, 8}, Setting{Mode::sequential, 1, 2, 2, 32},
                          Setting{Mode::sequential, 1, 1, 1, 32}, Setting{Mode::batch, 16, 2, 2, 16, 1},
                          Setting{Mode::batch, 3, 3, 0, 8, 2}}) {
    DenoiserConfig c;
    c.geometry = g;
    c.mode = s.mode;
    c.batch_size = s.batch;
    c.threads = s.threads;
    c.shards = s.shards;
    c.tile_width = s.tile;
    c.chunks_in_flight = s.in_flight;
    const auto decisions = run(model, events, c, 333);
    ASSERT_EQ(decisions.size(), events.size());
    for (std::size_t i = 0; i < events.size(); ++i) {
      ASSERT_EQ(decisions[i].score, reference[i]) << "batch " << s.batch << " threads " << s.threads << " shards " << s.shards << " event " << i;
      ASSERT_EQ(decisions[i].keep, reference[i] >= model->spec().threshold);
    }
  }
}

// A noise-calibrated model reads the stream's noise rate, measured before the chunk is split:
// it must not change with the settings either, and must equal the rate the graph samples store.
// Both forms of the calibration: the noise rate alone, and with support counts.
class CalibratedDenoiser : public ::testing::TestWithParam<bool> {};

TEST_P(CalibratedDenoiser, IsTheSameForEverySettingAndAsItsStoredSamples) {
  const bool with_counts = GetParam();
  const Geometry g{48, 32};
  test::ScratchDir dir;
  EventChunk stream;
  stream.events = test::crowded_stream(g, 3000, 22);
  for (std::size_t i = 0; i < stream.size(); ++i) stream.labels.push_back(i % 2 ? kReal : kNoise);
  test::write_events(dir.file("s.h5"), stream, g);
  ModelSpec spec;
  spec.T_us = 4000;
  spec.polarity = true;
  NoiseCalibration calibration;
  calibration.w = {1.2, -0.6, -0.2, 0.4};
  calibration.rate = {300, 5000};  // this short dense stream's scale
  if (with_counts) {
    calibration.support = {2, {1000, 10000, 60000}};
    calibration.table.resize(2 * 3 * 25);
    for (std::size_t i = 0; i < calibration.table.size(); ++i) calibration.table[i] = 0.05 * static_cast<double>(i % 17) - 0.3;
  }
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(spec, 8).with_calibration(calibration));
  GraphSamples samples;
  samples.T_us = spec.T_us;
  std::vector<std::uint64_t> every(stream.size());
  std::iota(every.begin(), every.end(), 0);
  auto reader = open_reader(dir.file("s.h5"));
  append_graph_samples(*reader, every, Window{spec.L, spec.T_us, spec.N_max}, 0, 0.5, 1, samples, calibration.rate, calibration.support);
  ASSERT_EQ(samples.support_counts.size(), stream.size() * calibration.support.windows());
  const std::vector<float> stored = score_graph_samples(*model, samples);
  std::set<float> rates(samples.noise_rate.begin(), samples.noise_rate.end());
  ASSERT_GT(rates.size(), 20u) << "the rate should vary along the stream";
  if (with_counts) {
    std::set<std::uint8_t> counts(samples.support_counts.begin(), samples.support_counts.end());
    ASSERT_GT(counts.size(), 5u) << "the counts should vary along the stream";
  }
  expect_scores_for_every_setting(model, stream.events, g, stored);
  // Each term changes the scores: the calibration against none, the counts against the rate alone.
  NoiseCalibration rate_only = calibration;
  rate_only.support = {};
  rate_only.table.clear();
  for (const auto& other : {model->with_calibration(std::nullopt), model->with_calibration(rate_only)}) {
    if (!with_counts && other.spec().calibration) continue;
    DenoiserConfig c;
    c.geometry = g;
    const auto scores = run(std::make_shared<const GnnTransformer>(other), stream.events, c, 97);
    std::size_t differ = 0;
    for (std::size_t i = 0; i < stream.size(); ++i) differ += scores[i].score != stored[i];
    EXPECT_GT(differ, stream.size() / 2) << other.spec().name() << " should score otherwise";
  }
  // Samples without rates or counts (an older file) or measured otherwise are refused, by name.
  GraphSamples older = samples;
  older.noise_rate.clear();
  EXPECT_THROW(score_graph_samples(*model, older), std::invalid_argument);
  GraphSamples other = samples;
  other.noise_support_us = 1000;
  try {
    score_graph_samples(*model, other);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("support 1000 us"), std::string::npos) << e.what();
  }
  if (with_counts) {
    GraphSamples uncounted = samples;
    uncounted.support_counts.clear();
    uncounted.support_windows_us.clear();
    EXPECT_THROW(score_graph_samples(*model, uncounted), std::invalid_argument);
    GraphSamples wider = samples;
    wider.support_radius = 3;
    EXPECT_THROW(score_graph_samples(*model, wider), std::invalid_argument);
  }
}

INSTANTIATE_TEST_SUITE_P(Denoiser, CalibratedDenoiser, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& info) { return info.param ? "RateAndSupportCounts" : "RateAlone"; });

// An adaptive operating point: probes are placed, measured and scored as the stream would have
// them, and every decision is the one a serial replay of the threshold over the events' and
// probes' scores gives, the same for every setting.
TEST(Denoiser, AdaptiveOperatingPointIsAReplayOfItsProbesForEverySetting) {
  const Geometry g{48, 32};
  const auto events = test::crowded_stream(g, 3000, 23);
  ModelSpec spec;
  spec.T_us = 4000;
  spec.polarity = true;
  NoiseCalibration calibration;
  calibration.w = {1.1, -0.5, -0.1, 0.3};
  calibration.rate = {300, 5000};
  calibration.support = {2, {1000, 10000}};
  calibration.table.resize(2 * 2 * 25);
  for (std::size_t i = 0; i < calibration.table.size(); ++i) calibration.table[i] = 0.04 * static_cast<double>(i % 13) - 0.2;
  const OperatingPointParams op{4, 20'000, 16, 32};
  const GnnTransformer fixed = GnnTransformer::random(spec, 9).with_calibration(calibration);
  auto adaptive = std::make_shared<const GnnTransformer>(fixed.with_operating_point(op));
  DenoiserConfig plain;
  plain.geometry = g;
  const auto raw = run(std::make_shared<const GnnTransformer>(fixed), events, plain, 97);  // the events' own scores
  // The probes, by hand: before every 4th event, at its time, measured on the events before it.
  const Window w{spec.L, spec.T_us, spec.N_max};
  NoiseRateEstimator rate(g, calibration.rate);
  std::vector<float> rates(events.size());
  rate.estimate(events, rates);
  SupportCounter counter(g, calibration.support);
  std::vector<std::uint8_t> counts(2), probe_counts(2);
  const float threshold = adaptive->spec().threshold;
  AdaptiveThreshold replay(op, std::log(threshold / (1.f - threshold)));
  // The model's logit of a graph built by brute force with the measures given.
  const auto logit_of = [&](const Event& at, const std::vector<Event>& before, float rate, const std::vector<std::uint8_t>& c) {
    std::vector<Event> stream(before);
    stream.push_back(at);
    GraphBatch b;
    b.reset(w.N_max, 1, 2);
    GraphBuilder(w).append(b, at, test::brute_force_neighbours(stream, before.size(), w));
    b.noise_rate[0] = rate;
    for (std::size_t d = 0; d < 2; ++d) b.support_counts[d * b.capacity] = c[d];
    float z = 0;
    fixed.score(b, &z, nullptr, true);
    return z;
  };
  std::int64_t last_probe = 0;
  std::size_t probes = 0;
  std::vector<Decision> expected(events.size());
  for (std::size_t i = 0; i < events.size(); ++i) {
    const std::vector<Event> before(events.begin(), events.begin() + static_cast<std::ptrdiff_t>(i));
    if (i % op.probe_every == 0) {
      const Event at = probe_at(i, events[i].t, g);
      counter.count_probe(at, probe_counts);
      replay.probe(logit_of(at, before, i > 0 ? rates[i - 1] : 0.f, probe_counts), probes++ ? static_cast<float>(events[i].t - last_probe) : 0.f);
      last_probe = events[i].t;
    }
    counter.count(std::span<const Event>(&events[i], 1), counts);
    const float z = logit_of(events[i], before, rates[i], counts), cut = replay.cut();
    // The logit and the probability agree: this is the event the plain run scored.
    ASSERT_NEAR(1.f / (1.f + std::exp(-z)), raw[i].score, 1e-6f) << "event " << i;
    expected[i].keep = replay.decide(z, events[i].t);
    expected[i].score = 1.f / (1.f + std::exp(cut - std::clamp(z, -AdaptiveThreshold::kLogitRange, AdaptiveThreshold::kLogitRange)));
  }
  std::size_t changed = 0;  // decisions the operating point moved away from the fixed threshold
  for (std::size_t i = 0; i < events.size(); ++i) changed += expected[i].keep != raw[i].keep;
  EXPECT_GT(changed, 0u);
  EXPECT_NE(replay.cut(), std::log(threshold / (1.f - threshold)));
  std::vector<float> scores;
  std::vector<std::uint8_t> keeps;
  for (const Decision& d : expected) scores.push_back(d.score), keeps.push_back(d.keep);
  expect_scores_for_every_setting(adaptive, events, g, scores, &keeps);
  // A threshold the caller sets is fixed: no probes, the model's plain decisions.
  DenoiserConfig given = plain;
  given.threshold = threshold;
  const auto at_given = run(adaptive, events, given, 97);
  for (std::size_t i = 0; i < events.size(); ++i) ASSERT_EQ(at_given[i].score, raw[i].score);
}

// A hot-pixel memory after the cut: the decisions of the adaptive operating point without it,
// replayed through the memory in stream order, for every setting; without it, the same model
// decides as before.
TEST(Denoiser, HotPixelMemoryIsAReplayOfTheCutsDecisionsForEverySetting) {
  const Geometry g{48, 32};
  auto events = test::crowded_stream(g, 3000, 25);
  for (std::size_t i = 0; i < events.size(); i += 3) events[i].x = 5, events[i].y = 7;  // a busy pixel
  ModelSpec spec;
  spec.T_us = 4000;
  OperatingPointParams op{4, 20'000, 16, 32};
  const auto cut_alone = std::make_shared<const GnnTransformer>(GnnTransformer::random(spec, 9).with_operating_point(op));
  op.hot_memory.min_removed = 3;
  op.hot_memory.bin_us = 10'000;
  op.hot_memory.min_share = 0.3;
  const auto with_memory = std::make_shared<const GnnTransformer>(cut_alone->with_operating_point(op));
  DenoiserConfig one;
  one.geometry = g;
  one.threads = one.shards = 1;
  const auto cut = run(cut_alone, events, one, 97);
  HotPixelMemory memory(g, op.hot_memory);
  std::vector<float> scores;
  std::vector<std::uint8_t> keeps;
  std::size_t removed_for_the_pixel = 0;
  for (std::size_t i = 0; i < events.size(); ++i) {
    const bool keep = memory.decide(events[i], cut[i].keep);
    removed_for_the_pixel += cut[i].keep && !keep;
    keeps.push_back(keep);
    scores.push_back(cut[i].keep && !keep ? cut[i].score * 0.5f : cut[i].score);
  }
  EXPECT_GT(removed_for_the_pixel, 20u);
  expect_scores_for_every_setting(with_memory, events, g, scores, &keeps);
  DenoiserConfig without = one;
  without.hot_pixel_memory = false;
  const auto off = run(with_memory, events, without, 97);
  for (std::size_t i = 0; i < events.size(); ++i) ASSERT_EQ(off[i].score, cut[i].score) << "event " << i;
}

// A model with stream inputs reads the rates, support counts and pixel activity the pipeline
// measures before its shards: its scores equal those of the graph samples, which the sampler
// measures on the same stream, for every setting.
TEST(Denoiser, StreamInputsAreMeasuredAsTheGraphSamplesMeasureThem) {
  const Geometry g{48, 32};
  test::ScratchDir dir;
  EventChunk stream;
  stream.events = test::crowded_stream(g, 3000, 24);
  for (std::size_t i = 0; i < stream.size(); ++i) stream.labels.push_back(i % 2 ? kReal : kNoise);
  test::write_events(dir.file("s.h5"), stream, g);
  ModelSpec spec;
  spec.T_us = 4000;
  spec.polarity = true;
  StreamInputSpec in;
  in.hidden = 8;
  in.measures.noise_rate = in.measures.event_rate = true;
  in.measures.rate = {300, 5000};
  in.measures.support = {2, {1000, 10000, 60000}};
  in.measures.activity_bin_us = 20'000;
  in.measures.activity_floor_us = 2'000;  // scaled, so that the first milliseconds differ from raw counts
  spec.stream_inputs = in;
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(spec, 12));
  GraphSamples samples;
  samples.T_us = spec.T_us;
  std::vector<std::uint64_t> every(stream.size());
  std::iota(every.begin(), every.end(), 0);
  auto reader = open_reader(dir.file("s.h5"));
  append_graph_samples(*reader, every, Window{spec.L, spec.T_us, spec.N_max}, 0, 0.5, 1, samples, in.measures.rate, in.measures.support,
                       in.measures.activity_bin_us, in.measures.activity_floor_us);
  std::set<float> activity(samples.activity.begin(), samples.activity.end()), rates(samples.event_rate.begin(), samples.event_rate.end());
  ASSERT_GT(activity.size(), 5u) << "the activity should vary along the stream";
  ASSERT_GT(rates.size(), 20u) << "the event rate should vary along the stream";
  const std::vector<float> stored = score_graph_samples(*model, samples);
  expect_scores_for_every_setting(model, stream.events, g, stored);
  // At an adaptive operating point, with probes measured among the events: the decisions of one
  // shard on one thread for every setting.
  auto adaptive = std::make_shared<const GnnTransformer>(model->with_operating_point(OperatingPointParams{4, 20'000, 16, 32}));
  DenoiserConfig one;
  one.geometry = g;
  one.threads = one.shards = 1;
  const auto reference = run(adaptive, stream.events, one, 97);
  std::vector<float> scores;
  std::vector<std::uint8_t> keeps;
  for (const Decision& d : reference) scores.push_back(d.score), keeps.push_back(d.keep);
  expect_scores_for_every_setting(adaptive, stream.events, g, scores, &keeps);
}

TEST(Denoiser, CallbackDeliversInInputOrderAndCountsInvalidEvents) {
  const Geometry g{20, 20};
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  std::vector<Event> events = test::crowded_stream(g, 1000, 4);
  events[10].x = 20;   // outside
  events[500].y = -1;  // outside
  DenoiserConfig c;
  c.geometry = g;
  c.batch_size = 50;
  Denoiser d(model, c);
  std::vector<Event> seen;
  std::size_t invalid = 0;
  d.set_callback([&](std::span<const Event> ev, std::span<const Decision> dec) {
    seen.insert(seen.end(), ev.begin(), ev.end());
    for (const auto& x : dec) invalid += !x.valid;
  });
  d.push(events);
  d.flush();
  ASSERT_EQ(seen.size(), events.size());
  EXPECT_EQ(seen, events);
  EXPECT_EQ(invalid, 2u);
  EXPECT_EQ(d.counts().invalid, 2u);
}

// A classical filter through the pipeline decides exactly as the filter run directly, in every
// mode, batch size and thread count.
TEST(Denoiser, FiltersThroughThePipelineDecideAsTheFilterAlone) {
  const Geometry g{48, 32};
  const auto events = test::crowded_stream(g, 3000, 31);
  for (const std::string spec : {"stcf:k=2,dt=2000", "refractory:period=300,baf:dt=800", "yang"}) {
    std::vector<Decision> direct(events.size());
    make_filter(spec, g)->decide(events, direct);
    for (const auto& [mode, batch, threads] : {std::tuple{Mode::batch, 256, 2}, std::tuple{Mode::batch, 7, 1}, std::tuple{Mode::sequential, 1, 2}}) {
      DenoiserConfig c;
      c.geometry = g;
      c.mode = mode;
      c.batch_size = static_cast<std::size_t>(batch);
      c.threads = threads;
      Denoiser d(make_filter(spec, g), c);
      std::vector<Decision> out;
      for (std::size_t i = 0; i < events.size(); i += 333) d.push(std::span<const Event>(events.data() + i, std::min<std::size_t>(333, events.size() - i)));
      d.flush();
      d.pull(out);
      ASSERT_EQ(out.size(), events.size()) << spec;
      for (std::size_t i = 0; i < events.size(); ++i) {
        ASSERT_EQ(out[i].keep, direct[i].keep) << spec << " batch " << batch << " event " << i;
        ASSERT_EQ(out[i].score, direct[i].score) << spec << " event " << i;
      }
    }
  }
}

// Under overload a live source cannot wait: events that would wait for the model (here the graph
// holds one chunk, and the events come faster than it decides them) are decided, in their
// place, by the fallback filter (shed) or removed (drop), and say so. The
// fallback has seen every event, so each shed decision is the one the filter alone gives on the
// whole stream; every event still has exactly one decision, in input order, and the counts add up.
TEST(Denoiser, UnderOverloadShedAndDropDecideWhatWouldMissTheBudgetAndCountIt) {
  const Geometry g{48, 32};
  const auto events = test::crowded_stream(g, 30000, 41);
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  std::vector<Decision> stcf(events.size());
  make_filter("stcf", g)->decide(events, stcf);
  for (const Overload policy : {Overload::shed, Overload::drop, Overload::block}) {
    DenoiserConfig c;
    c.geometry = g;
    c.threads = 2;
    c.overload = policy;
    c.chunks_in_flight = 1;
    Denoiser d(model, c);
    std::vector<Event> seen;
    std::vector<Decision> decided;
    d.set_callback([&](std::span<const Event> ev, std::span<const Decision> dec) {
      seen.insert(seen.end(), ev.begin(), ev.end());
      decided.insert(decided.end(), dec.begin(), dec.end());
    });
    for (std::size_t i = 0; i < events.size(); i += 1000) d.push(std::span<const Event>(events.data() + i, 1000));
    d.flush();
    ASSERT_EQ(seen.size(), events.size());
    for (std::size_t i = 0; i < events.size(); ++i) ASSERT_EQ(seen[i], events[i]) << "event " << i;
    ASSERT_EQ(decided.size(), events.size());
    std::uint64_t shed = 0, dropped = 0;
    for (std::size_t i = 0; i < events.size(); ++i) {
      const Decision& x = decided[i];
      if (x.by == kShed) {
        ++shed;
        ASSERT_EQ(x.keep, stcf[i].keep) << "event " << i;
        ASSERT_EQ(x.score, stcf[i].score) << "event " << i;
      }
      if (x.by == kDropped) {
        ++dropped;
        ASSERT_EQ(x.keep, 0) << "event " << i;
      }
    }
    const DenoiserCounts counts = d.counts();
    EXPECT_EQ(counts.shed, shed);
    EXPECT_EQ(counts.dropped, dropped);
    EXPECT_EQ(counts.kept + counts.removed, events.size());
    EXPECT_EQ(shed > 0, policy == Overload::shed);
    EXPECT_EQ(dropped > 0, policy == Overload::drop);
    // Each run of events the model did not decide is one episode, with its first event and its
    // length; a full graph began it or a wait past the level did, and says which.
    std::vector<std::pair<std::uint64_t, std::uint64_t>> runs;  // first event, events
    for (std::size_t i = 0; i < events.size(); ++i) {
      if (decided[i].by == kByDenoiser) continue;
      if (i == 0 || decided[i - 1].by == kByDenoiser) runs.push_back({i, 0});
      ++runs.back().second;
    }
    ASSERT_EQ(d.shed_episode_count(), runs.size());
    const std::vector<ShedEpisode> episodes = d.shed_episodes();
    ASSERT_EQ(episodes.size(), std::min(runs.size(), Denoiser::kShedEpisodesKept));
    for (std::size_t k = 0; k < episodes.size(); ++k) {
      EXPECT_EQ(episodes[k].first_event, runs[k].first) << "episode " << k;
      EXPECT_EQ(episodes[k].events, runs[k].second) << "episode " << k;
      if (k > 0) {
        EXPECT_GE(episodes[k].at_ns, episodes[k - 1].at_ns);
      }
      const bool full = episodes[k].cause == ShedEpisode::Cause::graph_full;
      EXPECT_TRUE(full ? episodes[k].chunks_in_graph >= episodes[k].chunk_room : episodes[k].oldest_waited_ns > episodes[k].level_ns) << describe(episodes[k]);
    }
  }
}

// Within the budget nothing is shed, and the decisions are those of the block policy.
TEST(Denoiser, WithinTheBudgetShedDecidesAsBlockDoes) {
  const Geometry g{48, 32};
  const auto events = test::crowded_stream(g, 5000, 43);
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  DenoiserConfig c;
  c.geometry = g;
  c.threads = 2;
  const auto blocked = run(model, events, c, 500);
  c.overload = Overload::shed;
  c.max_latency = std::chrono::hours(1);
  c.chunks_in_flight = 1 << 20;
  const auto shed = run(model, events, c, 500);
  ASSERT_EQ(shed.size(), blocked.size());
  for (std::size_t i = 0; i < events.size(); ++i) {
    ASSERT_EQ(shed[i].score, blocked[i].score) << i;
    ASSERT_EQ(shed[i].by, kByDenoiser) << i;
  }
}

// Under shed and drop the budget bounds the backlog, and the graph's room only memory: a burst of
// 64 chunks at once (a pause of the source's host, then its events) is far from the default
// room there and is left to the model, where a room of 32 chunks, the block policy's, sheds.
// A live source's denoiser: two threads, two shards, chunks of 128 events, shed.
DenoiserConfig live_config(const Geometry& g) {
  DenoiserConfig c;
  c.geometry = g;
  c.threads = 2;
  c.batch_size = 64;
  c.overload = Overload::shed;
  return c;
}

TEST(Denoiser, UnderShedABurstWithinTheBudgetIsLeftToTheModel) {
  const Geometry g{48, 32};
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  DenoiserConfig c = live_config(g);
  const std::size_t chunk = c.batch_size * 2;  // two shards
  const auto events = test::crowded_stream(g, 64 * chunk, 59);
  c.max_latency = std::chrono::hours(1);
  for (const std::size_t room : {std::size_t{0}, std::size_t{32}}) {
    c.chunks_in_flight = room;
    Denoiser d(model, c);
    d.push(events);
    d.flush();
    std::vector<Decision> out;
    d.pull(out);
    ASSERT_EQ(out.size(), events.size());
    // The producer hands on a chunk in microseconds and the model takes far longer for one, so
    // a room of 32 fills.
    if (room == 0) EXPECT_EQ(d.counts().shed, 0u);
    else EXPECT_GT(d.counts().shed, 0u);
  }
}

// A pause of the machine in a calm is ridden out (pipeline/shed_rule.hpp): here the output's
// thread stops for 100 ms at a light load, and nothing is shed; the backlog is the model's. A stop
// past the ride's limit (fifteen budgets, 300 ms) is shed.
TEST(Denoiser, UnderShedAPauseInACalmIsRiddenOutAndALongStopIsShed) {
  const Geometry g{48, 32};
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  const DenoiserConfig c = live_config(g);
  const std::size_t chunk = c.batch_size * 2;  // two shards
  const std::size_t chunks = 450;
  const auto events = test::crowded_stream(g, chunks * chunk, 61);
  // Two workers beside the source, as a live program sets it up: the source never helps, so it
  // goes on pushing (and looking) while the output stands still.
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads_for_tbb(c)));
  for (const auto stop : {std::chrono::milliseconds(100), std::chrono::milliseconds(700)}) {
    Denoiser d(model, c);
    std::size_t delivered = 0;
    bool stopped = false;
    d.set_callback([&](std::span<const Event>, std::span<const Decision> dec) {
      delivered += dec.size();
      if (!stopped && delivered > 300 * chunk) {
        stopped = true;
        std::this_thread::sleep_for(stop);
      }
    });
    // A chunk every 4 ms: a light load for the model, under the sanitizers too. The stop begins
    // at about 1.2 s, after a second of calm, and the pushes go on to 1.8 s, past the long stop's
    // ride.
    auto next = std::chrono::steady_clock::now();
    for (std::size_t i = 0; i < chunks; ++i) {
      d.push(std::span<const Event>(events.data() + i * chunk, chunk));
      next += std::chrono::milliseconds(4);
      std::this_thread::sleep_until(next);
    }
    d.flush();
    EXPECT_EQ(delivered, events.size());
    if (stop < std::chrono::milliseconds(300)) EXPECT_EQ(d.counts().shed, 0u);
    else EXPECT_GT(d.counts().shed, 0u);
  }
}

// A slower machine in a calm (pipeline/shed_rule.hpp): the output slows without standing still
// (here it takes 4 ms a chunk, for a chunk every 3 ms, 200 ms long: as a CPU taken by the host
// leaves the other one the stream alone), and the backlog ages past the budget but not past three:
// nothing is shed. The same slowdown with the arrivals rising (a chunk a millisecond, 100 ms) is an
// overload, and is shed at the calm's level.
TEST(Denoiser, UnderShedASlowerMachineInACalmIsGivenThreeBudgetsAndMoreArrivalsAreNot) {
  const Geometry g{48, 32};
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  DenoiserConfig c = live_config(g);
  c.max_latency = std::chrono::milliseconds(40);  // a hold-up is a quarter of it: 10 ms, far above a slow chunk's 4
  const std::size_t chunk = c.batch_size * 2;
  const std::size_t calm_chunks = 2300 / 3;      // 2.3 s at a chunk every 3 ms: past the calm's 50 budgets
  const auto events = test::crowded_stream(g, (calm_chunks + 200) * chunk, 67);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads_for_tbb(c)));
  for (const bool more_arrivals : {false, true}) {
    Denoiser d(model, c);
    std::atomic<bool> slow{false};
    std::size_t delivered = 0;
    d.set_callback([&](std::span<const Event>, std::span<const Decision> dec) {
      delivered += dec.size();
      if (slow) std::this_thread::sleep_for(std::chrono::milliseconds(4));
    });
    auto next = std::chrono::steady_clock::now();
    std::size_t i = 0;
    const auto pace = [&](std::size_t n, std::chrono::microseconds every) {
      for (std::size_t k = 0; k < n; ++k, ++i) {
        d.push(std::span<const Event>(events.data() + i * chunk, chunk));
        next += every;
        std::this_thread::sleep_until(next);
      }
    };
    pace(calm_chunks, std::chrono::milliseconds(3));
    slow = true;
    if (more_arrivals) pace(100, std::chrono::milliseconds(1));
    else pace(67, std::chrono::milliseconds(3));
    slow = false;
    d.flush();
    EXPECT_EQ(delivered, i * chunk);
    const auto episodes = d.shed_episodes();
    if (more_arrivals) {
      EXPECT_GT(d.counts().shed, 0u);
      ASSERT_FALSE(episodes.empty());
      EXPECT_FALSE(episodes.front().slowed) << describe(episodes.front());
    } else {
      EXPECT_EQ(d.counts().shed, 0u) << (episodes.empty() ? "" : describe(episodes.front()));
    }
  }
}

// The budget is the denoiser's: events that arrived long ago while the caller was elsewhere (a
// source that delivers late, a link with a constant delay) are not shed for it, while those that
// waited on a full graph are, whatever their arrival.
TEST(Denoiser, LatenessFromBeforeTheEventsReachedItIsNotShedFor) {
  const Geometry g{48, 32};
  const auto events = test::crowded_stream(g, 6000, 47);
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  for (const std::size_t in_flight : {std::size_t{1} << 20, std::size_t{1}}) {
    DenoiserConfig c;
    c.geometry = g;
    c.threads = 2;
    c.overload = Overload::shed;
    c.max_latency = std::chrono::milliseconds(100);
    c.chunks_in_flight = in_flight;
    Denoiser d(model, c);
    std::vector<Decision> out;
    for (std::size_t i = 0; i < events.size(); i += 1000) {
      // A second late on arrival, five times the budget; the caller then waits for the model.
      d.push(std::span<const Event>(events.data() + i, 1000), std::chrono::steady_clock::now() - std::chrono::seconds(1));
      if (in_flight > 1) d.flush();
    }
    d.flush();
    d.pull(out);
    ASSERT_EQ(out.size(), events.size());
    if (in_flight > 1) EXPECT_EQ(d.counts().shed, 0u);
    else EXPECT_GT(d.counts().shed, 0u);
  }
}

// Under shed and drop the caller is a live source's thread: `threads` workers run beside it, and
// with the budget far away it never runs graph work, so every decision comes from a worker. Under
// block with one thread the caller is the only one, and every decision is made on it.
TEST(Denoiser, UnderShedAndDropTheSourcesThreadStandsBesideTheWorkers) {
  const Geometry g{40, 30};
  // Whole chunks (one shard of 256), so that no partial one is left to the deadline's thread.
  const auto events = test::crowded_stream(g, 16 * 256, 53);
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  for (const Overload policy : {Overload::shed, Overload::drop, Overload::block}) {
    DenoiserConfig c;
    c.geometry = g;
    c.threads = 1;
    c.overload = policy;
    c.max_latency = std::chrono::hours(1);
    c.chunks_in_flight = 1 << 20;
    ASSERT_EQ(threads_for_tbb(c), policy == Overload::block ? 1 : 2);
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads_for_tbb(c)));
    const auto caller = std::this_thread::get_id();
    std::atomic<std::size_t> decided{0}, on_caller{0};
    Denoiser d(model, c);
    d.set_callback([&](std::span<const Event>, std::span<const Decision> dec) {
      on_caller += std::this_thread::get_id() == caller ? dec.size() : 0;
      decided += dec.size();
    });
    d.push(events);
    // No flush(), which would join the workers: the decisions must come without the caller.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (decided < events.size() && std::chrono::steady_clock::now() < give_up) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    EXPECT_EQ(decided.load(), events.size()) << static_cast<int>(policy);
    EXPECT_EQ(on_caller.load(), policy == Overload::block ? events.size() : 0u) << static_cast<int>(policy);
    d.flush();
  }
  DenoiserConfig sequential;
  sequential.mode = Mode::sequential;
  sequential.overload = Overload::shed;
  EXPECT_EQ(threads_for_tbb(sequential), sequential.threads);
}

// A source that goes quiet: its partial batch is sent once its oldest event is `deadline` old,
// without another push() or a flush(). (The wait below only bounds a failure; nothing is timed.)
TEST(Denoiser, DeadlineSendsAPartialBatchWithoutAnotherPush) {
  const Geometry g{20, 20};
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 2));
  const std::vector<Event> events = test::crowded_stream(g, 10, 6);
  DenoiserConfig c;
  c.geometry = g;
  c.batch_size = 256;
  c.deadline = std::chrono::microseconds(500);
  Denoiser d(model, c);
  d.push(events);
  std::vector<Decision> out;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (out.size() < events.size() && std::chrono::steady_clock::now() < give_up) {
    d.pull(out);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(out.size(), events.size());
}

// Latency is recorded for every event while recording is on, for none otherwise, and the record
// is emptied by taking it; the decisions are the same either way.
TEST(Denoiser, RecordsOneLatencyPerEventOnlyWhileAsked) {
  const Geometry g{30, 30};
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 4));
  const auto events = test::crowded_stream(g, 1200, 5);
  for (const auto& [mode, threads] : {std::pair{Mode::batch, 2}, std::pair{Mode::sequential, 1}}) {
    DenoiserConfig c;
    c.geometry = g;
    c.mode = mode;
    c.threads = threads;
    c.batch_size = 64;
    Denoiser d(model, c);
    const std::span<const Event> all(events);
    d.push(all.first(300));  // not recorded
    d.record_latency(true);
    d.push(all.subspan(300, 500));
    for (std::size_t i = 800; i < 1000; i += 7) d.push(all.subspan(i, std::min<std::size_t>(7, 1000 - i)));
    d.flush();
    const LatencyHistogram recorded = d.take_latencies();
    d.record_latency(false);
    d.push(all.subspan(1000));
    d.flush();
    EXPECT_EQ(recorded.count(), 700u) << "mode " << static_cast<int>(mode);
    EXPECT_GE(recorded.quantile_ns(0.0), 0.0);
    EXPECT_LE(recorded.quantile_ns(0.99), static_cast<double>(recorded.max_ns()));
    EXPECT_EQ(d.take_latencies().count(), 0u);
    std::vector<Decision> out;
    d.pull(out);
    DenoiserConfig plain = c;
    const auto want = run(model, events, plain, 4096);
    ASSERT_EQ(out.size(), want.size());
    for (std::size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i].score, want[i].score) << "event " << i;
  }
}

// The model's CPU time is timed on the batch that holds every 2048th event: over 4000 events the
// first and the one with event 2048, in either mode, and they took time.
TEST(Denoiser, SamplesTheModelsCpuTimePerEvent) {
  const Geometry g{30, 30};
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 4));
  const auto events = test::crowded_stream(g, 4000, 5);
  for (const auto& [mode, batch] : {std::pair{Mode::batch, std::size_t{64}}, std::pair{Mode::sequential, std::size_t{1}}}) {
    DenoiserConfig c;
    c.geometry = g;
    c.mode = mode;
    c.threads = mode == Mode::batch ? 2 : 1;
    c.batch_size = batch;
    Denoiser d(model, c);
    d.push(events);
    d.flush();
    const DenoiserCounts counts = d.counts();
    // Two batches timed (the shards' batches can be partial): at least an event each, at most whole.
    EXPECT_GE(counts.model_events_sampled, 2u) << "mode " << static_cast<int>(mode);
    EXPECT_LE(counts.model_events_sampled, 2 * batch);
    EXPECT_GT(counts.model_cpu_ns_sampled, 0u);
  }
}

TEST(Denoiser, OneShotProcessWritesTheKeptEvents) {
  const Geometry g{30, 30};
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 6));
  const auto events = test::crowded_stream(g, 800, 9);
  const auto ref = reference_scores(*model, events);
  DenoiserConfig c;
  c.geometry = g;
  c.threshold = 0.5f;
  Denoiser d(model, c);
  std::vector<Event> kept;
  d.process(events.begin(), events.end(), std::back_inserter(kept));
  std::vector<Event> want;
  for (std::size_t i = 0; i < events.size(); ++i)
    if (ref[i] >= 0.5f) want.push_back(events[i]);
  EXPECT_EQ(kept, want);
}

TEST(Denoiser, GoldenStreamThroughTheWholePipeline) {
  EVD_REQUIRE_SHARED_FILE(stream, "golden/stream-7q-2l.txt");
  EVD_REQUIRE_SHARED_FILE(weights, "golden/model-7q-2l.safetensors");
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::load(weights));
  std::ifstream in(stream);
  std::vector<Event> events;
  std::vector<double> expected;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    long long t;
    int x, y, p;
    double pr;
    s >> t >> x >> y >> p >> pr;
    events.push_back(Event{t, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), static_cast<std::uint8_t>(p)});
    expected.push_back(pr);
  }
  ASSERT_EQ(events.size(), 3000u);
  for (int threads : {1, 2}) {
    DenoiserConfig c;
    c.geometry = {24, 18};
    c.threads = threads;
    c.shards = threads == 1 ? 1 : 3;
    c.tile_width = 8;
    c.batch_size = 100;
    const auto decisions = run(model, events, c, 250);
    ASSERT_EQ(decisions.size(), events.size());
    for (std::size_t i = 0; i < events.size(); ++i) ASSERT_NEAR(decisions[i].score, expected[i], 1e-5) << "event " << i;
  }
}

}  // namespace
}  // namespace evd
