// The evaluation harness: which events each protocol scores, that a method's confusion is the
// one its decisions give, windows that add up, sweeps, unlabelled streams, and `evdenoise eval`
// end to end (tables printed, files written, bad arguments refused).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "io/graph_dataset.hpp"
#include "io/picture.hpp"
#include <evdenoise/writer.hpp>
#include "model/gnn_transformer.hpp"
#include "pipeline/evaluation.hpp"
#include <evdenoise/event_filter.hpp>
#include "stages/graph_sampling.hpp"
#include "stages/noise_injection.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

const Geometry kG{64, 48};

// A moving vertical bar (real) in 3 Hz/pixel shot noise, 0.5 s.
LabelledStream bar_in_noise() {
  LabelledStream s;
  s.geometry = kG;
  for (std::int64_t t = 0; t < 500'000; t += 100) {
    const int x = static_cast<int>((t / 5000) % kG.width);
    const int y = static_cast<int>((t / 100) % kG.height);
    s.events.push_back(Event{t, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), 1});
    s.labels.push_back(kReal);
  }
  NoiseSpec noise;
  noise.shot_rate_hz = 3;
  noise.seed = 5;
  EventChunk clean;
  clean.events = s.events;
  clean.labels = s.labels;
  NoiseInjector injector(kG, noise);
  EventChunk out;
  injector.inject(clean, out);
  s.events = out.events;
  s.labels = out.labels;
  return s;
}

// The same stream, written to `path` with its labels, for the command-line tests.
LabelledStream write_bar_in_noise(const std::string& path) {
  LabelledStream s = bar_in_noise();
  EventChunk chunk;
  chunk.events = s.events;
  chunk.labels = s.labels;
  test::write_events(path, chunk, kG);
  return s;
}

std::size_t count_real(const LabelledStream& s, const std::vector<std::uint8_t>& mask) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < mask.size(); ++i) n += mask[i] && s.labels[i] == kReal;
  return n;
}

TEST(Evaluation, BalancedScoresEqualClassesAfterTheWarmUpAndStreamScoresEverything) {
  const LabelledStream s = bar_in_noise();
  EvaluationOptions o;
  o.warmup_us = 50'000;
  const Evaluation balanced(s, o);
  const std::size_t real = count_real(s, balanced.scored());
  EXPECT_GT(real, 1000u);
  EXPECT_EQ(balanced.scored_count(), 2 * real);
  for (std::size_t i = 0; i < s.events.size(); ++i)
    if (balanced.scored()[i]) {
      ASSERT_GE(s.events[i].t, s.events.front().t + o.warmup_us) << "event " << i;
    }
  o.per_class = 100;
  EXPECT_EQ(Evaluation(s, o).scored_count(), 200u);
  EXPECT_EQ(Evaluation(s, o).scored(), Evaluation(s, o).scored());  // the same seed, the same draw
  o.seed = 2;
  EXPECT_NE(Evaluation(s, o).scored(), Evaluation(s, EvaluationOptions{Protocol::balanced, 50'000, 10'000, 100, 1, {}, {}, {}}).scored());

  o.protocol = Protocol::stream;
  const Evaluation stream(s, o);
  std::size_t after = 0;
  for (const Event& e : s.events) after += e.t >= s.events.front().t + o.warmup_us;
  EXPECT_EQ(stream.scored_count(), after);
}

TEST(Evaluation, AFiltersConfusionIsTheOneItsDecisionsGiveAndWindowsAddUp) {
  const LabelledStream s = bar_in_noise();
  EvaluationOptions o;
  o.protocol = Protocol::stream;
  o.warmup_us = 20'000;
  o.window_us = 10'000;
  const Evaluation eval(s, o);
  const MethodResult r = eval.filter("nnb", "nnb");
  // The filter run directly, one call for the whole stream.
  auto f = make_filter("nnb", kG);
  std::vector<Decision> d(s.events.size());
  f->decide(s.events, d);
  Confusion direct;
  for (std::size_t i = 0; i < d.size(); ++i) {
    ASSERT_EQ(r.keep[i], d[i].keep) << "event " << i;
    if (eval.scored()[i]) direct.add(s.labels[i] == kReal, d[i].keep);
  }
  EXPECT_EQ(r.confusion.tp, direct.tp);
  EXPECT_EQ(r.confusion.fp, direct.fp);
  EXPECT_EQ(r.confusion.tn, direct.tn);
  EXPECT_EQ(r.confusion.fn, direct.fn);
  Confusion sum;
  for (const Confusion& w : r.windows) sum += w;
  EXPECT_EQ(sum.total(), r.confusion.total());  // the stream protocol scores exactly the windowed events
  EXPECT_EQ(sum.tp, r.confusion.tp);
  EXPECT_EQ(r.windows.size(), 48u);  // (500 - 20) ms in 10 ms windows
  // NNb separates a bar from sparse noise: well above chance, and its dt sweep says so too.
  EXPECT_GT(*measures(r.confusion).accuracy, 0.8);
  EXPECT_EQ(r.roc_sweep, "dt");
  ASSERT_TRUE(r.roc.auc);
  EXPECT_GT(*r.roc.auc, 0.8);
  EXPECT_EQ(r.roc.points.front().fpr, 0);
  EXPECT_EQ(r.roc.points.back().tpr, 1);
  EXPECT_GT(r.seconds, 0);
}

TEST(Evaluation, HotPixelHasNoSweepAndUnlabelledStreamsGetOnlyKeptAndEsr) {
  LabelledStream s = bar_in_noise();
  const Evaluation eval(s, EvaluationOptions{});
  const MethodResult hot = eval.filter("hotpixel", "hotpixel");
  EXPECT_TRUE(hot.roc_sweep.empty());
  EXPECT_FALSE(hot.roc.auc);

  s.labels.clear();
  const Evaluation blind(s, EvaluationOptions{});
  EXPECT_FALSE(blind.labelled());
  EXPECT_EQ(blind.scored_count(), 0u);
  const MethodResult r = blind.filter("baf", "baf");
  EXPECT_EQ(r.confusion.total(), 0u);
  EXPECT_TRUE(r.windows.empty());
  EXPECT_GT(r.kept, 0u);
  EXPECT_LT(r.kept, s.events.size());
  EXPECT_FALSE(r.esr);  // under 30000 kept events: no whole ESR slice, so undefined
}

TEST(Evaluation, TheModelIsScoredByItsPipelineDecisionsWhateverTheThreads) {
  const LabelledStream s = bar_in_noise();
  const Evaluation eval(s, EvaluationOptions{});
  auto model = std::make_shared<const GnnTransformer>(GnnTransformer::random(ModelSpec{}, 3));
  DenoiserConfig one;
  one.geometry = kG;
  one.threads = 1;
  DenoiserConfig two = one;
  two.threads = 2;
  two.batch_size = 64;
  const MethodResult a = eval.model("m", "random", model, one);
  const MethodResult b = eval.model("m", "random", model, two);
  EXPECT_EQ(a.keep, b.keep);
  EXPECT_EQ(a.confusion.tp, b.confusion.tp);
  EXPECT_EQ(a.confusion.fp, b.confusion.fp);
  EXPECT_EQ(a.confusion.total(), eval.scored_count());
  EXPECT_EQ(a.roc_sweep, "score");
  ASSERT_TRUE(a.roc.auc && b.roc.auc);
  EXPECT_EQ(*a.roc.auc, *b.roc.auc);
  EXPECT_GT(a.roc.points.size(), 2u);
}

TEST(Evaluation, RefusesStreamsItCannotScore) {
  LabelledStream s = bar_in_noise();
  EvaluationOptions o;
  o.warmup_us = 10'000'000;  // longer than the stream
  EXPECT_THROW(Evaluation(s, o), std::invalid_argument);
  s.labels.pop_back();
  EXPECT_THROW(Evaluation(s, EvaluationOptions{}), std::invalid_argument);
  s.labels.assign(s.events.size(), kReal);  // one class only: nothing to balance
  EXPECT_THROW(Evaluation(s, EvaluationOptions{}), std::invalid_argument);
}

TEST(Evaluation, ChosenEventsCombineAcrossStreamsAndTheBestSettingIsTheSweepsMostAccurate) {
  const LabelledStream s = bar_in_noise();
  EvaluationOptions o;
  o.protocol = Protocol::chosen;
  o.warmup_us = 0;
  for (std::uint64_t i = 0; i < s.events.size(); i += 7) o.chosen.push_back(i);
  const Evaluation eval(s, o);
  EXPECT_EQ(eval.scored_count(), o.chosen.size());
  const MethodResult r = eval.filter("baf", "baf");
  EXPECT_EQ(r.confusion.total(), o.chosen.size());
  // Two copies combined: every count doubles, the ROC of summed sweeps is the same curve.
  const MethodResult both = combine({r, r});
  EXPECT_EQ(both.confusion.tp, 2 * r.confusion.tp);
  EXPECT_EQ(both.sweep[3].fn, 2 * r.sweep[3].fn);
  EXPECT_EQ(both.events, 2 * r.events);
  ASSERT_TRUE(both.roc.auc && r.roc.auc);
  EXPECT_NEAR(*both.roc.auc, *r.roc.auc, 1e-12);
  const auto best = best_setting(r);
  ASSERT_TRUE(best);
  for (const Confusion& c : r.sweep) EXPECT_LE(*measures(c).accuracy, best->score);
  EXPECT_THROW(combine({r, eval.filter("nnb", "nnb")}), std::invalid_argument);
  o.chosen = {s.events.size()};
  EXPECT_THROW(Evaluation(s, o), std::invalid_argument);  // past the end
}

// Tuned elsewhere: the best setting is the sweep's most accurate on the tuning events, reported
// with its accuracy on the scored ones; tuned on the scored events themselves, it is the plain best.
TEST(Evaluation, ABestSettingTunedOnOtherEventsIsScoredOnTheChosenOnes) {
  const LabelledStream s = bar_in_noise();
  EvaluationOptions o;
  o.protocol = Protocol::chosen;
  o.warmup_us = 0;
  for (std::uint64_t i = 0; i < s.events.size(); ++i) (i % 5 == 0 ? o.chosen : o.tune_on).push_back(i);
  const MethodResult r = Evaluation(s, o).filter("stcf", "stcf:k=3");
  ASSERT_EQ(r.tune_sweep.size(), r.sweep.size());
  ASSERT_GT(r.sweep.size(), 3u);
  std::size_t tuned = 0;
  for (std::size_t i = 0; i < r.tune_sweep.size(); ++i)
    if (*measures(r.tune_sweep[i]).accuracy > *measures(r.tune_sweep[tuned]).accuracy) tuned = i;
  const auto best = best_setting(r);
  ASSERT_TRUE(best);
  EXPECT_EQ(best->value, r.sweep_values[tuned]);
  EXPECT_EQ(best->tune_score, *measures(r.tune_sweep[tuned]).accuracy);
  EXPECT_EQ(best->score, *measures(r.sweep[tuned]).accuracy);
  EXPECT_EQ(r.tune_sweep[0].total(), o.tune_on.size());
  // combine() adds the tuning sweeps too.
  EXPECT_EQ(combine({r, r}).tune_sweep[1].tp, 2 * r.tune_sweep[1].tp);
  o.tune_on.clear();
  const MethodResult plain = Evaluation(s, o).filter("stcf", "stcf:k=3");
  EXPECT_TRUE(plain.tune_sweep.empty());
  const auto plain_best = best_setting(plain);
  ASSERT_TRUE(plain_best);
  EXPECT_EQ(plain_best->score, plain_best->tune_score);
  for (const Confusion& c : plain.sweep) EXPECT_LE(*measures(c).accuracy, plain_best->score);
  o.tune_on = {s.events.size()};
  EXPECT_THROW(Evaluation(s, o), std::invalid_argument);  // past the end
}

// Whole streams are tuned by balanced accuracy; scores tuned on other streams, when given, pick the
// setting; hot-pixel events are counted apart, with what each method kept of them.
TEST(Evaluation, StreamsPickByBalancedAccuracyOrByScoresFromElsewhereAndCountHotPixels) {
  LabelledStream s = bar_in_noise();
  EvaluationOptions o;
  o.protocol = Protocol::stream;
  o.warmup_us = 0;
  const std::uint32_t hot = 5 * static_cast<std::uint32_t>(kG.width) + 7;  // (7, 5)
  o.hot_pixels = {hot, 3};
  std::size_t hot_noise = 0;
  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const auto pixel = static_cast<std::uint32_t>(s.events[i].y) * static_cast<std::uint32_t>(kG.width) + static_cast<std::uint32_t>(s.events[i].x);
    hot_noise += s.labels[i] == kNoise && (pixel == hot || pixel == 3);
  }
  ASSERT_GT(hot_noise, 0u);
  MethodResult r = Evaluation(s, o).filter("stcf", "stcf:k=2");
  EXPECT_EQ(r.hot_events, hot_noise);
  std::size_t kept = 0;
  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const auto pixel = static_cast<std::uint32_t>(s.events[i].y) * static_cast<std::uint32_t>(kG.width) + static_cast<std::uint32_t>(s.events[i].x);
    kept += s.labels[i] == kNoise && (pixel == hot || pixel == 3) && r.keep[i];
  }
  EXPECT_EQ(r.hot_kept, kept);
  r.pick_by = PickBy::balanced_accuracy;
  std::size_t most = 0;
  for (std::size_t i = 0; i < r.sweep.size(); ++i)
    if (*measures(r.sweep[i]).balanced_accuracy > *measures(r.sweep[most]).balanced_accuracy) most = i;
  auto best = best_setting(r);
  ASSERT_TRUE(best);
  EXPECT_EQ(best->value, r.sweep_values[most]);
  EXPECT_EQ(best->score, *measures(r.sweep[most]).balanced_accuracy);
  // Scores from elsewhere that favour the last setting pick it, and are its tune score.
  r.tune_scores.assign(r.sweep.size(), 0.5);
  r.tune_scores.back() = 0.9;
  best = best_setting(r);
  ASSERT_TRUE(best);
  EXPECT_EQ(best->value, r.sweep_values.back());
  EXPECT_EQ(best->tune_score, 0.9);
  EXPECT_EQ(best->score, *measures(r.sweep.back()).balanced_accuracy);
  o.hot_pixels = {static_cast<std::uint32_t>(kG.width * kG.height)};
  EXPECT_THROW(Evaluation(s, o), std::invalid_argument);  // outside the sensor
}

TEST(FilterSweep, SweepsTheLastFiltersTimeParameterAroundItsValue) {
  const FilterSweep baf = filter_sweep("baf", kG);
  EXPECT_EQ(baf.key, "dt");
  ASSERT_EQ(baf.values.size(), 9u);
  EXPECT_EQ(baf.values.front(), 125);  // 2000 / 16
  EXPECT_EQ(baf.values[4], 2000);
  EXPECT_EQ(baf.values.back(), 32000);
  EXPECT_EQ(make_filter(baf.specs.back(), kG)->describe(), "baf:radius=1,dt=32000,k=1,polarity=0");
  // A given value is the centre; the later key wins; a chain sweeps its last filter.
  EXPECT_EQ(filter_sweep("stcf:k=3,dt=160", kG).values.front(), 10);
  EXPECT_EQ(make_filter(filter_sweep("hotpixel,stcf:dt=1600", kG).specs.front(), kG)->describe(),
            "hotpixel:learn=1000000,min_events=10000,stcf:radius=1,dt=100,k=2,polarity=1");
  EXPECT_EQ(filter_sweep("refractory", kG).key, "period");
  EXPECT_TRUE(filter_sweep("hotpixel", kG).specs.empty());
  // Small values do not repeat: dt = 4 gives 1, 2, 4, ... (1 us at least).
  EXPECT_EQ(filter_sweep("baf:dt=4", kG).values, (std::vector<double>{1, 2, 4, 8, 16, 32, 64}));
}

TEST(EvalCommand, PrintsBothTablesAndWritesTablesPlotsAndRenders) {
  test::ScratchDir dir;
  const LabelledStream s = write_bar_in_noise(dir.file("bar.h5"));
  std::string out;
  ASSERT_EQ(test::run_cli("eval " + dir.file("bar.h5") + " --filters nnb,stcf:k=1,dt=5000,hotpixel+baf --out " + dir.file("e"), &out), 0) << out;
  EXPECT_NE(out.find("accuracy"), std::string::npos) << out;
  EXPECT_NE(out.find("\nstcf:k=1,dt=5000 "), std::string::npos) << out;
  EXPECT_NE(out.find("\nhotpixel,baf "), std::string::npos) << out;
  EXPECT_NE(out.find("AUC"), std::string::npos) << out;
  for (const char* f : {"eval.csv", "eval.json", "windows.csv", "roc.png", "sr_nr.png", "render-input.png", "render-nnb.png"})
    EXPECT_TRUE(std::filesystem::exists(dir.file(std::string("e/") + f))) << f;
  EXPECT_EQ(read_png_gray(dir.file("e/render-input.png")).width, 2 * kG.width);
  // The JSON says what the library says for the same stream and options.
  const auto j = nlohmann::json::parse(std::ifstream(dir.file("e/eval.json")));
  ASSERT_EQ(j["groups"].size(), 1u);
  const auto& methods = j["groups"][0]["methods"];
  ASSERT_EQ(methods.size(), 3u);
  const MethodResult nnb = Evaluation(s, EvaluationOptions{}).filter("nnb", "nnb");
  EXPECT_EQ(methods[0]["confusion"]["TP"].get<std::uint64_t>(), nnb.confusion.tp);
  EXPECT_EQ(methods[0]["confusion"]["TN"].get<std::uint64_t>(), nnb.confusion.tn);
  EXPECT_EQ(j["protocol"], "balanced");

  // A graph-sample file of the same stream: scored at its test samples, by scene tag and over all.
  ASSERT_EQ(test::run_cli("dataset build " + dir.file("d.h5") + " " + dir.file("bar.h5") + "@bar --per-class 300"), 0);
  ASSERT_EQ(test::run_cli("eval --dataset " + dir.file("d.h5") + " --filters nnb,baf --out " + dir.file("g"), &out), 0) << out;
  EXPECT_NE(out.find("the test split, 120 sampled events"), std::string::npos) << out;  // 20 % of 300 real + 300 noise
  EXPECT_NE(out.find("accuracy by group"), std::string::npos) << out;
  const auto g = nlohmann::json::parse(std::ifstream(dir.file("g/eval.json")));
  ASSERT_EQ(g["groups"].size(), 2u);  // "bar" and "all"
  EXPECT_EQ(g["groups"][0]["group"], "bar");
  EXPECT_EQ(g["groups"][1]["methods"][0]["confusion"]["TP"].get<std::uint64_t>() + g["groups"][1]["methods"][0]["confusion"]["FN"].get<std::uint64_t>(), 60u);

  EXPECT_NE(test::run_cli("eval " + dir.file("bar.h5") + " --filters nosuch --out " + dir.file("f")), 0);
  EXPECT_NE(test::run_cli("eval " + dir.file("bar.h5") + " --filters none --out " + dir.file("f")), 0);  // nothing to evaluate
  EXPECT_NE(test::run_cli("eval " + dir.file("missing.h5")), 0);
}

// `model calibrate` fits a model to the noise rates and support counts of a graph-sample file;
// `eval --dataset` decides the scene through the pipeline, which measures both itself, and must
// find what the stored samples say.
TEST(ModelCalibrateCommand, WritesACalibratedModelThatThePipelineScoresAsItsSamples) {
  test::ScratchDir dir;
  write_bar_in_noise(dir.file("bar.h5"));
  std::string out;
  ASSERT_EQ(test::run_cli("dataset build " + dir.file("d.h5") + " " + dir.file("bar.h5") + "@bar --per-class 300"), 0);
  ASSERT_EQ(test::run_cli("model init " + dir.file("m.safetensors") + " --polarity"), 0);
  ASSERT_EQ(test::run_cli("model calibrate " + dir.file("m.safetensors") + " --data " + dir.file("d.h5") + " --out " + dir.file("c.safetensors"), &out), 0) << out;
  EXPECT_NE(out.find("z = "), std::string::npos) << out;
  const GnnTransformer calibrated = GnnTransformer::load(dir.file("c.safetensors"));
  ASSERT_TRUE(calibrated.spec().calibration.has_value());
  // The samples carry support counts (dataset build's default), so the fit has count terms.
  EXPECT_EQ(calibrated.spec().calibration->support, SupportCountParams::standard());
  EXPECT_EQ(calibrated.spec().calibration->table.size(), 2u * 9u * 81u);
  EXPECT_NE(calibrated.spec().extra_metadata.at("calibrated_with").find("model calibrate"), std::string::npos);
  ASSERT_EQ(test::run_cli("model calibrate " + dir.file("m.safetensors") + " --data " + dir.file("d.h5") + " --rate-only --out " + dir.file("r.safetensors"), &out),
            0)
      << out;
  EXPECT_TRUE(GnnTransformer::load(dir.file("r.safetensors")).spec().calibration->support.windows_us.empty());
  // A tag's emphasis is recorded with the command; a tag the samples lack, a malformed or a
  // non-positive factor, or one without --weigh-tags is refused.
  const std::string calibrate = "model calibrate " + dir.file("m.safetensors") + " --data " + dir.file("d.h5") + " --out " + dir.file("e.safetensors");
  ASSERT_EQ(test::run_cli(calibrate + " --weigh-tags --tag-weight bar=2", &out), 0) << out;
  EXPECT_NE(GnnTransformer::load(dir.file("e.safetensors")).spec().extra_metadata.at("calibrated_with").find("--weigh-tags --tag-weight bar=2 "),
            std::string::npos);
  // One value per --tag-weight: the model after it is not taken for a second one.
  EXPECT_EQ(test::run_cli("model calibrate --weigh-tags --tag-weight bar=2 " + dir.file("m.safetensors") + " --data " + dir.file("d.h5") + " --out " +
                          dir.file("e.safetensors")),
            0);
  for (const char* bad : {"1lux=2", "bar", "bar=", "=2", "bar=2x", "bar=0", "bar=-1"})
    EXPECT_NE(test::run_cli(calibrate + " --weigh-tags --tag-weight " + bad), 0) << bad;
  EXPECT_NE(test::run_cli(calibrate + " --tag-weight bar=2"), 0);
  const GraphSamples samples = read_graph_samples(dir.file("d.h5"));
  const std::vector<float> p = score_graph_samples(calibrated, samples);
  Confusion stored;
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (samples.split[i] == 1) stored.add(samples.label[i] == kReal, p[i] >= calibrated.spec().threshold);
  ASSERT_EQ(test::run_cli("eval --dataset " + dir.file("d.h5") + " --filters none --model " + dir.file("c.safetensors") + " --out " + dir.file("g"), &out), 0)
      << out;
  const auto g = nlohmann::json::parse(std::ifstream(dir.file("g/eval.json")));
  const auto& confusion = g["groups"][0]["methods"][0]["confusion"];
  EXPECT_EQ(confusion["TP"].get<std::uint64_t>(), stored.tp);
  EXPECT_EQ(confusion["FP"].get<std::uint64_t>(), stored.fp);
  EXPECT_EQ(confusion["TN"].get<std::uint64_t>(), stored.tn);
  EXPECT_EQ(confusion["FN"].get<std::uint64_t>(), stored.fn);
  // A file without rates cannot calibrate: a clear refusal, not a crash.
  GraphSamples older = samples;
  older.noise_rate.clear();
  write_graph_samples(dir.file("old.h5"), older);
  EXPECT_NE(test::run_cli("model calibrate " + dir.file("m.safetensors") + " --data " + dir.file("old.h5") + " --out " + dir.file("x.safetensors")), 0);
}

// `eval --dataset --tune-on train`: a filter's setting is picked on the train split and scored on
// the test split; the report says so, and refuses to tune and score on the same split.
TEST(EvalCommand, TunesFiltersOnTheTrainSplitWhenAsked) {
  test::ScratchDir dir;
  write_bar_in_noise(dir.file("bar.h5"));
  std::string out;
  ASSERT_EQ(test::run_cli("dataset build " + dir.file("d.h5") + " " + dir.file("bar.h5") + "@bar --per-class 300"), 0);
  ASSERT_EQ(test::run_cli("eval --dataset " + dir.file("d.h5") + " --filters stcf,baf --tune-on train --out " + dir.file("t"), &out), 0) << out;
  EXPECT_NE(out.find("best on the train split"), std::string::npos) << out;
  EXPECT_NE(out.find("picked on the train split"), std::string::npos) << out;
  ASSERT_EQ(test::run_cli("eval --dataset " + dir.file("d.h5") + " --filters stcf,baf --out " + dir.file("s"), &out), 0) << out;
  EXPECT_NE(out.find("on these very events"), std::string::npos) << out;
  EXPECT_NE(test::run_cli("eval --dataset " + dir.file("d.h5") + " --filters stcf --tune-on train --split all --out " + dir.file("x")), 0);
}

// eval --tune-from: each filter's setting is the one with the best mean balanced accuracy over the
// tuning streams' eval.json; the summary names it, scores it here, and puts the oracle beside it.
TEST(EvalCommand, TunesFiltersOnOtherStreamsAndSummarisesTheModelAgainstThem) {
  test::ScratchDir dir;
  LabelledStream bar = write_bar_in_noise(dir.file("bar.h5"));
  // Two tuning streams: the same bar under other noise.
  for (const auto& [name, rate] : std::vector<std::pair<std::string, double>>{{"t1", 1.0}, {"t2", 8.0}}) {
    EventChunk clean;
    for (std::size_t i = 0; i < bar.events.size(); ++i)
      if (bar.labels[i] == kReal) clean.events.push_back(bar.events[i]);
    NoiseSpec noise;
    noise.shot_rate_hz = rate;
    noise.seed = 11;
    NoiseInjector injector(kG, noise);
    EventChunk out;
    injector.inject(clean, out);
    test::write_events(dir.file(name + ".h5"), out, kG);
  }
  const std::string filters = " --protocol stream --warmup-ms 0 --filters stcf,baf";
  std::string out;
  for (const char* t : {"t1", "t2"}) ASSERT_EQ(test::run_cli("eval " + dir.file(std::string(t) + ".h5") + filters + " --out " + dir.file(std::string(t) + ".eval"), &out), 0) << out;
  ASSERT_EQ(test::run_cli("model init " + dir.file("m.safetensors") + " --polarity"), 0);
  test::write_bytes(dir.file("hot.csv"), "x,y,rate_hz,polarity\n7,5,100,on\n");
  ASSERT_EQ(test::run_cli("eval " + dir.file("bar.h5") + filters + " --model " + dir.file("m.safetensors") + " --hot-pixels " + dir.file("hot.csv") +
                              " --tune-from " + dir.file("t1.eval") + " " + dir.file("t2.eval") + " --out " + dir.file("e"),
                          &out),
            0)
      << out;
  EXPECT_NE(out.find("best filter tuned elsewhere"), std::string::npos) << out;
  EXPECT_TRUE(std::filesystem::exists(dir.file("e/transfer-roc.png")));
  std::ifstream in(dir.file("e/transfer.json"));
  const nlohmann::json summary = nlohmann::json::parse(in);
  // The tuned setting, recomputed from the tuning streams' own tables.
  const auto sweep_of = [&](const std::string& folder, const std::string& method) {
    std::ifstream f(dir.file(folder + "/eval.json"));
    const nlohmann::json j = nlohmann::json::parse(f);
    for (const auto& m : j["groups"][0]["methods"])
      if (m["method"] == method) return m["sweep"];
    return nlohmann::json();
  };
  double best = -1, best_value = 0;
  std::string best_filter;
  for (const char* method : {"stcf", "baf"}) {
    const nlohmann::json a = sweep_of("t1.eval", method), b = sweep_of("t2.eval", method);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      const auto ba = [](const nlohmann::json& e) {
        const double tp = e["TP"], fp = e["FP"], tn = e["TN"], fn = e["FN"];
        return (tp / (tp + fn) + tn / (tn + fp)) / 2;
      };
      const double mean = (ba(a[i]) + ba(b[i])) / 2;
      if (mean > best) best = mean, best_value = a[i]["value"], best_filter = method;
    }
  }
  EXPECT_EQ(summary["train_tuned"]["filter"], best_filter);
  EXPECT_EQ(summary["train_tuned"]["value"].get<double>(), best_value);
  EXPECT_NEAR(summary["train_tuned"]["tune_score"].get<double>(), best, 1e-12);
  EXPECT_GE(summary["oracle"]["score"].get<double>(), summary["train_tuned"]["score"].get<double>());
  EXPECT_GE(summary["oracle"]["score"].get<double>(), summary["best_here_of_train_tuned"]["score"].get<double>());
  EXPECT_TRUE(summary["model"]["AUC"].is_number());
  EXPECT_GT(summary["model"]["hot_events"].get<std::uint64_t>(), 0u);
  EXPECT_NEAR(summary["margin_over_oracle"].get<double>(), summary["model"]["score"].get<double>() - summary["oracle"]["score"].get<double>(), 1e-12);
  // A tuning folder without one of the filters, or none at all, is refused.
  EXPECT_NE(test::run_cli("eval " + dir.file("bar.h5") + " --protocol stream --filters stcf,nnb --tune-from " + dir.file("t1.eval") + " --out " + dir.file("x")), 0);
  EXPECT_NE(test::run_cli("eval " + dir.file("bar.h5") + filters + " --tune-from " + dir.file("nowhere") + " --out " + dir.file("x")), 0);
}

TEST(FilterCommand, UsesTheShippedModelByDefaultAndScoresLabelledInput) {
  test::ScratchDir dir;
  const LabelledStream s = write_bar_in_noise(dir.file("bar.h5"));
  std::string out;
  ASSERT_EQ(test::run_cli("filter " + dir.file("bar.h5") + " " + dir.file("kept.h5"), &out), 0) << out;
  const std::string shipped = GnnTransformer::load(EVD_SOURCE_DIR "/data/models/default.safetensors").spec().name();
  EXPECT_NE(out.find("data/models/default.safetensors (" + shipped), std::string::npos) << out;
  // The accuracy line counts every event once: TP + FP + TN + FN is the stream.
  const auto at = out.find("labels      TP ");
  ASSERT_NE(at, std::string::npos) << out;
  unsigned long long tp = 0, fp = 0, tn = 0, fn = 0;
  ASSERT_EQ(std::sscanf(out.c_str() + at, "labels      TP %llu  FP %llu  TN %llu  FN %llu", &tp, &fp, &tn, &fn), 4) << out;
  EXPECT_EQ(tp + fp + tn + fn, s.events.size());
  // A bar in sparse noise: the shipped model keeps most of it and removes most of the noise.
  EXPECT_GT(static_cast<double>(tp) / static_cast<double>(tp + fn), 0.8);
  EXPECT_GT(static_cast<double>(tn) / static_cast<double>(tn + fp), 0.8);
}


TEST(ModelCommand, OperatingPointSetsTheModeAndTheFixedThreshold) {
  test::ScratchDir dir;
  ASSERT_EQ(test::run_cli("model init " + dir.file("m.safetensors") + " --adaptive"), 0);
  ASSERT_TRUE(GnnTransformer::load(dir.file("m.safetensors")).spec().operating_point.has_value());
  ASSERT_EQ(test::run_cli("model operating-point " + dir.file("m.safetensors") + " fixed --threshold 0.7 --out " + dir.file("f.safetensors")), 0);
  const ModelSpec fixed = GnnTransformer::load(dir.file("f.safetensors")).spec();
  EXPECT_FALSE(fixed.operating_point.has_value());
  EXPECT_FLOAT_EQ(fixed.threshold, 0.7f);
  // Without --threshold the model's own is kept; out of [0, 1] it is refused.
  ASSERT_EQ(test::run_cli("model operating-point " + dir.file("f.safetensors") + " adaptive --out " + dir.file("a.safetensors")), 0);
  EXPECT_FLOAT_EQ(GnnTransformer::load(dir.file("a.safetensors")).spec().threshold, 0.7f);
  EXPECT_NE(test::run_cli("model operating-point " + dir.file("f.safetensors") + " fixed --threshold 1.5 --out " + dir.file("b.safetensors")), 0);
}

}  // namespace
}  // namespace evd
