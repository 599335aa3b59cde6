// `evdenoise eval LABELLED_INPUT`: the classical filters (and a model) compared on one labelled
// stream: the paper's table, the field's measures with each method's throughput here, CSV and
// JSON, a ROC plot, SR/NR over time, and before/after renders.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/reader_flags.hpp"
#include "io/chart.hpp"
#include "io/picture.hpp"
#include "io/reader.hpp"
#include "pipeline/evaluation.hpp"
#include "stages/filters/event_filter.hpp"

namespace evd::app {
namespace {

// The paper's Table II filters first (Yang, Khodamoradi, Liu by 2 and by 4, NNb), then the rest.
const std::vector<std::string> kAllFilters = {"yang", "khodamoradi", "liu:s=1", "liu:s=2", "nnb", "baf", "stcf", "refractory", "hotpixel"};

// "a,b:k=1,dt=5,c+d": methods split at commas, except that a token with '=' belongs to the
// method before it; '+' chains filters within a method (make_filter's comma).
std::vector<std::string> split_methods(const std::string& list) {
  if (list == "all") return kAllFilters;
  if (list == "none" || list.empty()) return {};
  std::vector<std::string> methods;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = list.find(',', start);
    const std::string token = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    start = comma == std::string::npos ? list.size() + 1 : comma + 1;
    if (token.find('=') != std::string::npos && token.find(':') == std::string::npos && !methods.empty())
      methods.back() += "," + token;
    else
      methods.push_back(token);
  }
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

std::string text(const Measure& m, const char* format = "%.4f") {
  if (!m) return "undefined";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, *m);
  return buf;
}

nlohmann::json json_of(const Measure& m) { return m ? nlohmann::json(*m) : nlohmann::json(nullptr); }

std::string auc_text(const MethodResult& r) {
  if (r.roc_sweep.empty()) return "no sweep";
  return text(r.roc.auc, "%.3f") + " (" + r.roc_sweep + ")";
}

double mev_per_s(const MethodResult& r, std::size_t events) { return r.seconds > 0 ? static_cast<double>(events) / r.seconds / 1e6 : 0.0; }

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

void print_tables(const Evaluation& eval, const std::vector<MethodResult>& results, std::size_t events) {
  const auto& o = eval.options();
  if (eval.labelled()) {
    std::printf("\n%s protocol: %zu events scored of %zu, after a %.0f ms warm-up\n",
                o.protocol == Protocol::balanced ? "balanced (equal real and noise)" : "stream (every event)", eval.scored_count(), events,
                static_cast<double>(o.warmup_us) / 1000.0);
    std::printf("\n%-28s %10s %10s %10s %10s %10s\n", "method", "TP", "FP", "TN", "FN", "accuracy");
    for (const auto& r : results) {
      const Measures m = measures(r.confusion);
      std::printf("%-28s %10llu %10llu %10llu %10llu %9s%%\n", r.name.c_str(), static_cast<unsigned long long>(r.confusion.tp),
                  static_cast<unsigned long long>(r.confusion.fp), static_cast<unsigned long long>(r.confusion.tn),
                  static_cast<unsigned long long>(r.confusion.fn), m.accuracy ? text(*m.accuracy * 100, "%.2f").c_str() : "undefined");
    }
    std::printf("\n%-28s %6s %6s %6s %6s %6s %6s %9s %8s %7s %16s %6s %9s\n", "method", "TPR", "TNR", "FPR", "F1", "SR", "NR", "SNR TP/FN",
                "outSNR", "SNR dB", "AUC (swept)", "ESR", "Mev/s");
    for (const auto& r : results) {
      const Measures m = measures(r.confusion);
      std::printf("%-28s %6s %6s %6s %6s %6s %6s %9s %8s %7s %16s %6s %9.2f\n", r.name.c_str(), text(m.tpr, "%.3f").c_str(),
                  text(m.tnr, "%.3f").c_str(), text(m.fpr, "%.3f").c_str(), text(m.f1, "%.3f").c_str(), text(m.sr, "%.3f").c_str(),
                  text(m.nr, "%.3f").c_str(), text(m.paper_snr, "%.2f").c_str(), text(m.out_snr, "%.2f").c_str(), text(m.snr_db, "%.1f").c_str(),
                  auc_text(r).c_str(), text(r.esr, "%.2f").c_str(), mev_per_s(r, events));
    }
    std::printf("\nSR = TP/(TP+FP), NR = FN/(TN+FN), SNR = TP/FN as the paper defines them; outSNR = TP/FP; SNR dB = 10 log10(TP/FP).\n");
    std::printf("AUC: score = threshold sweep of the model; dt/period = parameter sweep of a rule filter (1/16 to 16 times its value).\n");
  } else {
    std::printf("\nno labels in the input: only what needs none (kept events, the ESR of the kept stream)\n");
    std::printf("\n%-28s %10s %8s %6s %9s\n", "method", "kept", "kept %", "ESR", "Mev/s");
    for (const auto& r : results)
      std::printf("%-28s %10llu %7.1f%% %6s %9.2f\n", r.name.c_str(), static_cast<unsigned long long>(r.kept),
                  100.0 * static_cast<double>(r.kept) / static_cast<double>(events), text(r.esr, "%.2f").c_str(), mev_per_s(r, events));
  }
  std::printf("ESR (E-MLB) of the kept events, 30000-event slices. Mev/s: deciding the whole stream once on this machine");
  for (const auto& r : results)
    if (!r.timed_as.empty()) {
      std::printf(" (filters: %s", r.timed_as.c_str());
      break;
    }
  for (const auto& r : results)
    if (r.roc_sweep == "score") {
      std::printf("; the model: %s", r.timed_as.c_str());
      break;
    }
  std::printf(").\n");
}

void write_tables(const std::filesystem::path& dir, const std::string& input, const Evaluation& eval, const std::vector<MethodResult>& results,
                  std::size_t events) {
  std::ofstream csv(dir / "eval.csv");
  csv << "method,settings,scored,TP,FP,TN,FN,accuracy,SR,NR,SNR_paper,TPR,TNR,FPR,F1,outSNR,SNR_dB,AUC,AUC_swept,ESR,kept,seconds,Mev_per_s,timed_as\n";
  const auto cell = [](const Measure& m) { return m ? text(m, "%.6g") : std::string(); };  // empty cell: undefined
  nlohmann::json j;
  j["input"] = input;
  j["protocol"] = eval.options().protocol == Protocol::balanced ? "balanced" : "stream";
  j["warmup_us"] = eval.options().warmup_us;
  j["window_us"] = eval.options().window_us;
  j["seed"] = eval.options().seed;
  j["events"] = events;
  j["scored"] = eval.scored_count();
  j["labelled"] = eval.labelled();
  std::ofstream windows(dir / "windows.csv");
  windows << "method,window_start_us,TP,FP,TN,FN,SR,NR\n";
  for (const auto& r : results) {
    const Measures m = measures(r.confusion);
    csv << '"' << r.name << "\",\"" << r.settings << "\"," << eval.scored_count() << ',' << r.confusion.tp << ',' << r.confusion.fp << ','
        << r.confusion.tn << ',' << r.confusion.fn << ',' << cell(m.accuracy) << ',' << cell(m.sr) << ',' << cell(m.nr) << ','
        << cell(m.paper_snr) << ',' << cell(m.tpr) << ',' << cell(m.tnr) << ',' << cell(m.fpr) << ',' << cell(m.f1) << ','
        << cell(m.out_snr) << ',' << cell(m.snr_db) << ',' << cell(r.roc.auc) << ',' << r.roc_sweep << ',' << cell(r.esr) << ','
        << r.kept << ',' << r.seconds << ',' << mev_per_s(r, events) << ",\"" << r.timed_as << "\"\n";
    nlohmann::json jm;
    jm["method"] = r.name;
    jm["settings"] = r.settings;
    jm["confusion"] = {{"TP", r.confusion.tp}, {"FP", r.confusion.fp}, {"TN", r.confusion.tn}, {"FN", r.confusion.fn}};
    jm["measures"] = {{"accuracy", json_of(m.accuracy)}, {"SR", json_of(m.sr)},   {"NR", json_of(m.nr)},
                      {"SNR_paper", json_of(m.paper_snr)}, {"TPR", json_of(m.tpr)}, {"TNR", json_of(m.tnr)},
                      {"FPR", json_of(m.fpr)},           {"F1", json_of(m.f1)},   {"outSNR", json_of(m.out_snr)},
                      {"SNR_dB", json_of(m.snr_db)},     {"ESR", json_of(r.esr)}};
    jm["roc"] = {{"swept", r.roc_sweep}, {"auc", json_of(r.roc.auc)}, {"points", nlohmann::json::array()}};
    for (const auto& p : r.roc.points) jm["roc"]["points"].push_back({p.fpr, p.tpr});
    jm["kept"] = r.kept;
    jm["seconds"] = r.seconds;
    jm["mev_per_s"] = mev_per_s(r, events);
    jm["timed_as"] = r.timed_as;
    jm["windows"] = nlohmann::json::array();
    for (std::size_t k = 0; k < r.windows.size(); ++k) {
      const Confusion& c = r.windows[k];
      const Measures w = measures(c);
      const std::int64_t start = eval.windows_start_us() + static_cast<std::int64_t>(k) * eval.options().window_us;
      windows << '"' << r.name << "\"," << start << ',' << c.tp << ',' << c.fp << ',' << c.tn << ',' << c.fn << ',' << cell(w.sr) << ','
              << cell(w.nr) << '\n';
      jm["windows"].push_back({{"start_us", start}, {"TP", c.tp}, {"FP", c.fp}, {"TN", c.tn}, {"FN", c.fn}, {"SR", json_of(w.sr)}, {"NR", json_of(w.nr)}});
    }
    j["methods"].push_back(jm);
  }
  std::ofstream(dir / "eval.json") << j.dump(1) << '\n';
  if (!csv || !windows) throw FormatError((dir / "eval.csv").string(), 0, "cannot write the tables");
}

void write_plots(const std::filesystem::path& dir, const Evaluation& eval, const std::vector<MethodResult>& results, std::int64_t t0) {
  Chart roc{"ROC on the scored events", "FPR (noise kept)", "TPR (signal kept)", 0.0, 1.0, 0.0, 1.0, true, {}};
  for (const auto& r : results) {
    if (r.roc.points.empty()) continue;
    ChartSeries s{r.name + " (" + r.roc_sweep + ") AUC " + text(r.roc.auc, "%.3f"), {}, {}, r.roc_sweep != "score", r.roc_sweep != "score"};
    for (const auto& p : r.roc.points) s.x.push_back(p.fpr), s.y.push_back(p.tpr);
    roc.series.push_back(std::move(s));
  }
  write_charts_png((dir / "roc.png").string(), {roc});

  const double ms = static_cast<double>(eval.options().window_us) / 1000.0;
  Chart sr{"SR = TP/(TP+FP) per " + text(ms, "%g") + " ms window", "time since the first event (s)", "SR", std::nullopt, std::nullopt, 0.0, 1.0, false, {}};
  Chart nr{"NR = FN/(TN+FN) per " + text(ms, "%g") + " ms window", "time since the first event (s)", "NR", std::nullopt, std::nullopt, 0.0, 1.0, false, {}};
  for (const auto& r : results) {
    ChartSeries s{r.name, {}, {}, false, false}, n{r.name, {}, {}, false, false};
    for (std::size_t k = 0; k < r.windows.size(); ++k) {
      const double t = static_cast<double>(eval.windows_start_us() - t0 + static_cast<std::int64_t>(k) * eval.options().window_us) / 1e6;
      const Measures m = measures(r.windows[k]);
      s.x.push_back(t), s.y.push_back(m.sr.value_or(NAN));
      n.x.push_back(t), n.y.push_back(m.nr.value_or(NAN));
    }
    sr.series.push_back(std::move(s));
    nr.series.push_back(std::move(n));
  }
  write_charts_png((dir / "sr_nr.png").string(), {sr, nr});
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

}  // namespace

Runner add_eval_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("eval", "compare the classical filters (and a model) on a labelled recording");
  struct Args {
    std::string in, filters = "all", model, protocol = "balanced", out;
    double warmup_ms = 100, window_ms = 10, render_ms = 20;
    std::size_t per_class = 0, batch = 256;
    std::uint64_t seed = 1;
    int threads = 2;
    ReaderFlags reader;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "a labelled event file (from inject, simulate or label; unlabelled: ESR only)")->required();
  cmd->add_option("--filters", a->filters,
                  "all, none, or filter specs separated by commas (nnb,stcf:k=3,dt=2000); '+' chains filters (hotpixel+stcf)")
      ->capture_default_str();
  cmd->add_option("--model", a->model, "also evaluate this model (.safetensors), through the pipeline");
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
    std::vector<std::string> methods;
    try {
      methods = split_methods(a->filters);
    } catch (const std::exception& e) {
      throw CLI::ValidationError("--filters", e.what());
    }
    if (methods.empty() && a->model.empty()) throw CLI::ValidationError("--filters", "nothing to evaluate: no filter and no --model");
    int status = 0;
    const LabelledStream stream = read_stream(a->in, a->reader.options(), status);
    if (stream.events.empty()) throw CLI::ValidationError("IN", a->in + " holds no events");
    for (const auto& m : methods) try {
        make_filter(m, stream.geometry);
      } catch (const std::invalid_argument& e) {
        throw CLI::ValidationError("--filters", e.what());
      }
    if (stream.labels.empty()) spdlog::warn("{} has no per-event labels: only kept events and ESR can be measured", a->in);

    EvaluationOptions options;
    options.protocol = a->protocol == "stream" ? Protocol::stream : Protocol::balanced;
    options.warmup_us = static_cast<std::int64_t>(std::llround(a->warmup_ms * 1000));
    options.window_us = std::max<std::int64_t>(1, std::llround(a->window_ms * 1000));
    options.per_class = a->per_class;
    options.seed = a->seed;
    const Evaluation eval(stream, options);

    std::vector<MethodResult> results;
    const std::size_t total = methods.size() + (a->model.empty() ? 0 : 1);
    for (const auto& m : methods) {
      spdlog::info("[{}/{}] {}: deciding {} events, then {} sweep settings", results.size() + 1, total, m, stream.events.size(),
                   eval.labelled() ? filter_sweep(m, stream.geometry).specs.size() : 0);
      results.push_back(eval.filter(m, m));
    }
    if (!a->model.empty()) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(a->threads));
      auto model = std::make_shared<const GnnTransformer>(GnnTransformer::load(a->model));
      const ModelSpec& ms = model->spec();
      DenoiserConfig config;
      config.geometry = stream.geometry;
      config.threads = a->threads;
      config.batch_size = a->batch;
      spdlog::info("[{}/{}] model {}: deciding {} events", total, total, a->model, stream.events.size());
      results.push_back(eval.model("GNN-Transformer", "model " + a->model + " (" + std::to_string(ms.quantities) + "Q, " + std::to_string(ms.layers) + " layers)",
                                   std::move(model), config));
    }
    print_tables(eval, results, stream.events.size());

    const std::filesystem::path dir = a->out.empty() ? std::filesystem::path(std::filesystem::path(a->in).filename().string() + ".eval") : std::filesystem::path(a->out);
    std::filesystem::create_directories(dir);
    write_tables(dir, a->in, eval, results, stream.events.size());
    const std::int64_t t0 = stream.events.front().t;
    if (eval.labelled()) write_plots(dir, eval, results, t0);
    const std::int64_t middle = (eval.windows_start_us() + stream.events.back().t) / 2;
    const auto half = static_cast<std::int64_t>(a->render_ms * 500);
    write_renders(dir, stream, results, middle - half, middle + half);
    std::printf("\nwrote %s: eval.csv, eval.json%s, render-*.png (%.0f ms at %.3f s)\n", dir.string().c_str(),
                eval.labelled() ? ", windows.csv, roc.png, sr_nr.png" : "", a->render_ms, static_cast<double>(middle - t0) / 1e6);
    return status;
  };
}

}  // namespace evd::app
