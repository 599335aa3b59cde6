// `evdenoise eval LABELLED_INPUT`: the classical filters (and a model) compared on one labelled
// stream: the paper's table, the field's measures with each method's throughput here, CSV and
// JSON, a ROC plot, SR/NR over time, and before/after renders.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include "app/command_homes.hpp"
#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/reader_flags.hpp"
#include "app/eval_report.hpp"
#include "model/gnn_transformer.hpp"
#include "io/graph_dataset.hpp"
#include "io/picture.hpp"
#include <evdenoise/reader.hpp>
#include "pipeline/evaluation.hpp"
#include <evdenoise/event_filter.hpp>

namespace evd::app {
namespace {

// The paper's Table II filters first (Yang, Khodamoradi, Liu by 2 and by 4, NNb), then the rest.
const std::vector<std::string> kAllFilters = {"yang", "khodamoradi", "liu:s=1", "liu:s=2", "nnb", "baf", "stcf", "refractory", "hotpixel"};

// "a,b:k=1,dt=5,c+d": the methods are split as a filter chain is (split_filter_chain); '+' chains
// filters within a method (make_filter's comma).
std::vector<std::string> split_methods(const std::string& list) {
  if (list == "all") return kAllFilters;
  if (list == "none" || list.empty()) return {};
  std::vector<std::string> methods = split_filter_chain(list);
  for (std::string& m : methods)
    for (std::size_t i = 0; i + 1 < m.size(); ++i)
      if (m[i] == '+' && std::isalpha(static_cast<unsigned char>(m[i + 1]))) m[i] = ',';
  return methods;
}

std::string slug(const std::string& name) {
  std::string s;
  for (const char c : name) s += std::isalnum(static_cast<unsigned char>(c)) ? c : '-';
  return s;
}

LabelledStream read_stream(const std::string& path, const ReaderOptions& options, int& status) {
  auto reader = open_reader(path, options);
  LabelledStream s;
  s.geometry = reader->geometry();
  Progress progress("reading", reader->file_size());
  EventChunk chunk;
  try {
    while (reader->read(chunk)) {
      s.events.insert(s.events.end(), chunk.events.begin(), chunk.events.end());
      if (reader->has_labels()) s.labels.insert(s.labels.end(), chunk.labels.begin(), chunk.labels.end());
      progress.update(reader->bytes_read(), s.events.size());
    }
  } catch (const FormatError& e) {
    progress.finish();
    spdlog::error("{}", e.what());
    spdlog::error("evaluating the {} events before the fault", s.events.size());
    status = 2;
  }
  progress.finish();
  if (reader->stats().out_of_geometry)
    spdlog::warn("{} events outside the {}x{} geometry were counted and left out", reader->stats().out_of_geometry, s.geometry.width,
                 s.geometry.height);
  if (!s.geometry.known()) throw CLI::ValidationError("IN", path + ": the sensor geometry is unknown; give --geometry WxH");
  return s;
}

// The input of one window by label, and each method's decisions on it by confusion class.
void write_renders(const std::filesystem::path& dir, const LabelledStream& s, const std::vector<MethodResult>& results, std::int64_t begin,
                   std::int64_t end) {
  const auto first = std::lower_bound(s.events.begin(), s.events.end(), begin, [](const Event& e, std::int64_t t) { return e.t < t; }) - s.events.begin();
  const auto last = std::lower_bound(s.events.begin(), s.events.end(), end, [](const Event& e, std::int64_t t) { return e.t < t; }) - s.events.begin();
  const std::span<const Event> window(s.events.data() + first, static_cast<std::size_t>(last - first));
  const auto render = [&](const std::string& name, const std::vector<std::uint8_t>* keep) {
    std::vector<EventClass> classes;
    for (auto i = first; i < last; ++i) {
      const auto at = static_cast<std::size_t>(i);
      classes.push_back(event_class(s.events[at].p, s.labels.empty() ? std::nullopt : std::optional<bool>(s.labels[at] == kReal),
                                    keep ? std::optional<bool>((*keep)[at] != 0) : std::nullopt));
    }
    write_png((dir / ("render-" + name + ".png")).string(), paint_events(s.geometry, window, classes, nullptr, 2));
  };
  render("input", nullptr);
  for (const auto& r : results) render(slug(r.name), &r.keep);
}


struct EvalArgs {
  std::string in, dataset, split = "test", tune_on = "scored", filters = "all", model, protocol = "balanced", out, pick_by = "auto", hot_pixels;
  std::vector<std::string> tune_from;
  double warmup_ms = 100, window_ms = 10, render_ms = 20;
  std::size_t per_class = 0, batch = 256;
  std::uint64_t seed = 1;
  int threads = 2;
  ReaderFlags reader;
};

// Every method on one stream: the filters, then the model when there is one.
std::vector<MethodResult> evaluate_methods(const Evaluation& eval, const std::vector<std::string>& filters,
                                           const std::shared_ptr<const GnnTransformer>& model, const EvalArgs& a, const Geometry& geometry,
                                           const std::string& what) {
  std::vector<MethodResult> results;
  const std::size_t total = filters.size() + (model ? 1 : 0);
  for (const auto& f : filters) {
    spdlog::info("{}[{}/{}] {}", what, results.size() + 1, total, f);
    results.push_back(eval.filter(f, f));
  }
  if (model) {
    DenoiserConfig config;
    config.geometry = geometry;
    config.threads = a.threads;
    config.batch_size = a.batch;
    spdlog::info("{}[{}/{}] model {}", what, total, total, a.model);
    const ModelSpec& ms = model->spec();
    results.push_back(eval.model("GNN-Transformer", "model " + a.model + " (" + ms.name() + ")",
                                 model, config));
  }
  return results;
}

PickBy pick_by_of(const EvalArgs& a) {
  if (a.pick_by == "auto") return a.protocol == "stream" ? PickBy::balanced_accuracy : PickBy::accuracy;
  return a.pick_by == "balanced" ? PickBy::balanced_accuracy : PickBy::accuracy;
}

// x,y per line (a header line and further columns allowed: `evdenoise inject`'s OUT.hot.csv), as
// pixel numbers of `geometry`.
std::vector<std::uint32_t> read_hot_pixels(const std::string& path, const Geometry& geometry) {
  std::ifstream in(path);
  if (!in) throw CLI::ValidationError("--hot-pixels", "cannot read " + path);
  std::vector<std::uint32_t> pixels;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (line.empty() || !std::isdigit(static_cast<unsigned char>(line[0]))) continue;  // the header
    int x = -1, y = -1;
    if (std::sscanf(line.c_str(), "%d,%d", &x, &y) != 2 || !geometry.contains(x, y))
      throw CLI::ValidationError("--hot-pixels", path + " line " + std::to_string(number) + ": '" + line + "' is not x,y inside " + geometry.to_string());
    pixels.push_back(static_cast<std::uint32_t>(y) * static_cast<std::uint32_t>(geometry.width) + static_cast<std::uint32_t>(x));
  }
  return pixels;
}

// Each filter's setting tuned on other streams: for every setting of its sweep, the pick measure
// on each stream of `dirs` (their eval.json, the same filters run by `evdenoise eval`), averaged
// over the streams, so that every training recording counts the same however long it is.
void tune_from(std::vector<MethodResult>& results, const std::vector<std::string>& dirs) {
  std::vector<nlohmann::json> tuned;
  for (const auto& dir : dirs) {
    const std::filesystem::path path = std::filesystem::path(dir) / "eval.json";
    std::ifstream in(path);
    if (!in) throw CLI::ValidationError("--tune-from", "cannot read " + path.string() + " (the output of `evdenoise eval` on a tuning stream)");
    try {
      tuned.push_back(nlohmann::json::parse(in));
    } catch (const std::exception& e) {
      throw CLI::ValidationError("--tune-from", path.string() + ": " + e.what());
    }
  }
  for (MethodResult& r : results) {
    if (r.roc_sweep == "score" || r.sweep.empty()) continue;
    std::vector<double> sum(r.sweep.size(), 0.0);
    for (std::size_t d = 0; d < tuned.size(); ++d) {
      const nlohmann::json* found = nullptr;
      for (const auto& g : tuned[d]["groups"])
        for (const auto& m : g["methods"])
          if (m["method"] == r.name) found = &m;
      const std::string where = std::filesystem::path(dirs[d]).string();
      if (!found) throw CLI::ValidationError("--tune-from", where + " has no results of " + r.name + ": run the same --filters there");
      const auto& sweep = (*found)["sweep"];
      if (sweep.size() != r.sweep_values.size()) throw CLI::ValidationError("--tune-from", where + ": " + r.name + " was swept over other settings");
      for (std::size_t i = 0; i < sweep.size(); ++i) {
        if (sweep[i]["value"].get<double>() != r.sweep_values[i]) throw CLI::ValidationError("--tune-from", where + ": " + r.name + " was swept over other settings");
        const Confusion c{sweep[i]["TP"].get<std::uint64_t>(), sweep[i]["FP"].get<std::uint64_t>(), sweep[i]["TN"].get<std::uint64_t>(),
                          sweep[i]["FN"].get<std::uint64_t>()};
        const Measure m = pick_measure(c, r.pick_by);
        if (!m) throw CLI::ValidationError("--tune-from", where + ": " + r.name + " has an undefined measure at setting " + std::to_string(r.sweep_values[i]) + " (one class only?)");
        sum[i] += *m;
      }
    }
    r.tune_scores.clear();
    for (const double v : sum) r.tune_scores.push_back(v / static_cast<double>(tuned.size()));
  }
}

EvaluationOptions options_of(const EvalArgs& a) {
  EvaluationOptions o;
  o.protocol = a.protocol == "stream" ? Protocol::stream : Protocol::balanced;
  o.warmup_us = static_cast<std::int64_t>(std::llround(a.warmup_ms * 1000));
  o.window_us = std::max<std::int64_t>(1, std::llround(a.window_ms * 1000));
  o.per_class = a.per_class;
  o.seed = a.seed;
  return o;
}

void check_filters(const std::vector<std::string>& filters, const Geometry& geometry) {
  for (const auto& m : filters) try {
      make_filter(m, geometry);
    } catch (const std::invalid_argument& e) {
      throw CLI::ValidationError("--filters", e.what());
    }
}

int evaluate_stream(const EvalArgs& a, const std::vector<std::string>& filters, const std::shared_ptr<const GnnTransformer>& model) {
  int status = 0;
  const LabelledStream stream = read_stream(a.in, a.reader.options(), status);
  if (stream.events.empty()) throw CLI::ValidationError("IN", a.in + " holds no events");
  check_filters(filters, stream.geometry);
  if (stream.labels.empty()) spdlog::warn("{} has no per-event labels: only kept events and ESR can be measured", a.in);
  EvaluationOptions options = options_of(a);
  if (!a.hot_pixels.empty()) options.hot_pixels = read_hot_pixels(a.hot_pixels, stream.geometry);
  const Evaluation eval(stream, options);
  std::vector<MethodResult> results = evaluate_methods(eval, filters, model, a, stream.geometry, "");
  for (auto& r : results) r.pick_by = pick_by_of(a);
  if (!a.tune_from.empty()) tune_from(results, a.tune_from);
  const auto& o = eval.options();
  if (eval.labelled()) {
    std::printf("\n%s protocol: %zu events scored of %zu, after a %.0f ms warm-up\n",
                o.protocol == Protocol::balanced ? "balanced (equal real and noise)" : "stream (every event)", eval.scored_count(), stream.events.size(),
                static_cast<double>(o.warmup_us) / 1000.0);
    print_labelled_tables(results);
  } else {
    print_unlabelled_table(results);
  }
  const std::string tuned_on = a.tune_from.empty() ? "" : std::to_string(a.tune_from.size()) + " tuning streams (--tune-from)";
  print_notes(results, tuned_on);

  const std::filesystem::path dir = a.out.empty() ? std::filesystem::path(std::filesystem::path(a.in).filename().string() + ".eval") : std::filesystem::path(a.out);
  std::filesystem::create_directories(dir);
  nlohmann::json header = {{"input", a.in}, {"protocol", a.protocol}, {"warmup_us", o.warmup_us}, {"window_us", o.window_us},
                           {"seed", o.seed}, {"events", stream.events.size()}, {"scored", eval.scored_count()}, {"labelled", eval.labelled()}};
  write_tables(dir, header, {{"all", results}}, eval.windows_start_us(), o.window_us);
  const std::int64_t t0 = stream.events.front().t;
  if (eval.labelled()) {
    write_roc_png(dir / "roc.png", results);
    write_sr_nr_png(dir / "sr_nr.png", results, eval.windows_start_us(), o.window_us, t0);
    if (!a.tune_from.empty()) {
      nlohmann::json summary = transfer_summary(results);
      summary["input"] = a.in;
      summary["tuned_on"] = a.tune_from;
      print_transfer_summary(summary);
      std::ofstream(dir / "transfer.json") << summary.dump(1) << '\n';
      write_transfer_roc_png(dir / "transfer-roc.png", results, summary, std::filesystem::path(a.in).filename().string());
    }
  }
  const std::int64_t middle = (eval.windows_start_us() + stream.events.back().t) / 2;
  const auto half = static_cast<std::int64_t>(a.render_ms * 500);
  write_renders(dir, stream, results, middle - half, middle + half);
  std::printf("\nwrote %s: eval.csv, eval.json%s%s, render-*.png (%.0f ms at %.3f s)\n", dir.string().c_str(),
              eval.labelled() ? ", windows.csv, roc.png, sr_nr.png" : "", eval.labelled() && !a.tune_from.empty() ? ", transfer.json, transfer-roc.png" : "", a.render_ms, static_cast<double>(middle - t0) / 1e6);
  return status;
}

// A graph-sample file's split: every scene stream is decided whole, and scored at its sampled
// events, so that filters and the model are judged on exactly the samples the model is trained
// and tested on (the paper's balanced sets); results by scene tag and over all.
int evaluate_dataset(const EvalArgs& a, const std::vector<std::string>& filters, const std::shared_ptr<const GnnTransformer>& model) {
  const GraphSamples samples = read_graph_samples(a.dataset);
  const int split = a.split == "train" ? 0 : a.split == "test" ? 1 : -1;
  const bool tune_on_train = a.tune_on == "train";
  if (tune_on_train && split != 1) throw CLI::ValidationError("--tune-on", "train needs --split test: tuning and scoring on the same samples is --tune-on scored");
  std::vector<std::vector<std::uint64_t>> chosen(samples.scenes.size()), tune(samples.scenes.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (split < 0 || samples.split[i] == split) chosen.at(samples.scene[i]).push_back(samples.event_index[i]);
    if (tune_on_train && samples.split[i] == 0) tune.at(samples.scene[i]).push_back(samples.event_index[i]);
  }
  std::map<std::string, std::vector<std::vector<MethodResult>>> by_tag;  // tag -> per scene -> per method
  std::vector<std::vector<MethodResult>> every;
  std::size_t scored = 0;
  for (std::size_t s = 0; s < samples.scenes.size(); ++s) {
    if (chosen[s].empty()) continue;
    const auto& scene = samples.scenes[s];
    int status = 0;
    const LabelledStream stream = read_stream(scene.path, a.reader.options(), status);
    if (status != 0) throw FormatError(scene.path, 0, "scene " + std::to_string(s) + " of " + a.dataset + " cannot be read whole");
    if (stream.labels.empty()) throw FormatError(scene.path, 0, "scene " + std::to_string(s) + " of " + a.dataset + " has no labels");
    if (every.empty()) check_filters(filters, stream.geometry);
    EvaluationOptions o = options_of(a);
    o.protocol = Protocol::chosen;
    o.warmup_us = 0;
    std::sort(chosen[s].begin(), chosen[s].end());
    o.chosen = chosen[s];
    std::sort(tune[s].begin(), tune[s].end());
    o.tune_on = tune[s];
    const Evaluation eval(stream, o);
    scored += eval.scored_count();
    const std::string what = "scene " + std::to_string(s + 1) + "/" + std::to_string(samples.scenes.size()) + " " + (scene.tag.empty() ? scene.path : scene.tag) + " ";
    auto results = evaluate_methods(eval, filters, model, a, stream.geometry, what);
    for (auto& r : results) r.keep.clear(), r.keep.shrink_to_fit(), r.pick_by = pick_by_of(a);
    by_tag[scene.tag.empty() ? scene.path : scene.tag].push_back(results);
    every.push_back(std::move(results));
  }
  if (every.empty()) throw CLI::ValidationError("--split", a.dataset + " has no sample in the " + a.split + " split");
  const auto combined = [](const std::vector<std::vector<MethodResult>>& scenes) {
    std::vector<MethodResult> out;
    for (std::size_t m = 0; m < scenes.front().size(); ++m) {
      std::vector<MethodResult> parts;
      for (const auto& scene : scenes) parts.push_back(scene[m]);
      out.push_back(combine(parts));
    }
    return out;
  };
  std::vector<ResultGroup> groups;
  for (const auto& [tag, scenes] : by_tag) groups.push_back({tag, combined(scenes)});
  groups.push_back({"all", combined(every)});
  std::printf("\n%s: the %s split, %zu sampled events (balanced: half real) from %zu scenes, each scene decided whole\n", a.dataset.c_str(),
              a.split.c_str(), scored, every.size());
  print_labelled_tables(groups.back().results);
  const std::string tuned_on = tune_on_train ? "the train split" : "";
  print_group_tables(groups, tuned_on);
  print_best_filters(groups, tuned_on);
  print_notes(groups.back().results, tuned_on);
  const std::filesystem::path dir = a.out.empty() ? std::filesystem::path(std::filesystem::path(a.dataset).filename().string() + ".eval") : std::filesystem::path(a.out);
  std::filesystem::create_directories(dir);
  write_tables(dir, {{"dataset", a.dataset}, {"split", a.split}, {"tune_on", a.tune_on}, {"scored", scored}, {"scenes", every.size()}}, groups, 0, 1);
  write_roc_png(dir / "roc.png", groups.back().results);
  std::printf("\nwrote %s: eval.csv, eval.json, roc.png\n", dir.string().c_str());
  return 0;
}

}  // namespace

Runner add_eval_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", std::string(summary_of("eval")));
  auto a = std::make_shared<EvalArgs>();
  auto* in = cmd->add_option("IN", a->in, "a labelled event file (from inject, simulate or label; unlabelled: ESR only)");
  auto* dataset = cmd->add_option("--dataset", a->dataset, "instead of IN: a graph-sample file (dataset build); its scenes are scored at their samples");
  in->excludes(dataset);
  dataset->excludes(in);
  cmd->add_option("--split", a->split, "--dataset: which samples are scored")->check(CLI::IsMember({"test", "train", "all"}))->capture_default_str();
  cmd->add_option("--tune-on", a->tune_on,
                  "--dataset: where a filter's best setting is picked: the scored samples themselves (an upper bound), or the train split "
                  "(with --split test: tuned as the model is trained)")
      ->check(CLI::IsMember({"scored", "train"}))
      ->capture_default_str();
  cmd->add_option("--filters", a->filters,
                  "all, none, or filter specs separated by commas (nnb,stcf:k=3,dt=2000); '+' chains filters (hotpixel+stcf)")
      ->capture_default_str();
  cmd->add_option("--model", a->model, "also evaluate this model (.safetensors), through the pipeline");
  cmd->add_option("--pick-by", a->pick_by, "what a filter's best setting maximises: accuracy, balanced ((TPR + TNR) / 2), or auto "
                                            "(balanced for the stream protocol, accuracy for balanced sets, where they are equal)")
      ->check(CLI::IsMember({"auto", "accuracy", "balanced"}))
      ->capture_default_str();
  cmd->add_option("--tune-from", a->tune_from,
                  "IN: pick each filter's setting on other streams instead, the folders of their `evdenoise eval --out` (same --filters), "
                  "by the mean over them; writes transfer.json and transfer-roc.png (the model against the filters tuned there and the best here)");
  cmd->add_option("--hot-pixels", a->hot_pixels, "IN: a list of hot pixels (x,y per line; `evdenoise inject` writes OUT.hot.csv): how many of their events each method removes");
  cmd->add_option("--protocol", a->protocol, "balanced (equal real and noise events, the paper's) or stream (every event)")
      ->check(CLI::IsMember({"balanced", "stream"}))
      ->capture_default_str();
  cmd->add_option("--out", a->out, "folder for eval.csv, eval.json, windows.csv, roc.png, sr_nr.png, render-*.png (default: IN's name + .eval)");
  cmd->add_option("--warmup-ms", a->warmup_ms, "decided but not scored, so that filters start with a history")->check(CLI::Range(0.0, 1e7))->capture_default_str();
  cmd->add_option("--window-ms", a->window_ms, "SR/NR window (the paper: 10 ms, 5 ms in low light)")->check(CLI::Range(0.001, 1e7))->capture_default_str();
  cmd->add_option("--per-class", a->per_class, "balanced: events of each class (0: all of the smaller class)")->capture_default_str();
  cmd->add_option("--seed", a->seed, "balanced: which events are drawn")->capture_default_str();
  cmd->add_option("--render-ms", a->render_ms, "length of the rendered window, in the middle of the scored time")->check(CLI::Range(0.001, 1e7))->capture_default_str();
  cmd->add_option("--threads", a->threads, "the model's pipeline threads, the calling one included")->check(CLI::Range(1, 256))->capture_default_str();
  cmd->add_option("--batch", a->batch, "the model's micro-batch")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  a->reader.add_to(*cmd);
  return [a]() {
    if (a->in.empty() && a->dataset.empty()) throw CLI::RequiredError("IN or --dataset");
    if (!a->dataset.empty() && (!a->tune_from.empty() || !a->hot_pixels.empty()))
      throw CLI::ValidationError("--tune-from", "--tune-from and --hot-pixels take a labelled IN, not --dataset");
    std::vector<std::string> filters;
    try {
      filters = split_methods(a->filters);
    } catch (const std::exception& e) {
      throw CLI::ValidationError("--filters", e.what());
    }
    if (filters.empty() && a->model.empty()) throw CLI::ValidationError("--filters", "nothing to evaluate: no filter and no --model");
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(a->threads));
    std::shared_ptr<const GnnTransformer> model;
    if (!a->model.empty()) model = std::make_shared<const GnnTransformer>(GnnTransformer::load(a->model));
    return a->dataset.empty() ? evaluate_stream(*a, filters, model) : evaluate_dataset(*a, filters, model);
  };
}

}  // namespace evd::app
