#include "app/eval_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "io/chart.hpp"
#include <evdenoise/error.hpp>

namespace evd::app {
namespace {

nlohmann::json json_of(const Measure& m) { return m ? nlohmann::json(*m) : nlohmann::json(nullptr); }

std::string auc_text(const MethodResult& r) {
  if (r.roc_sweep.empty()) return "no sweep";
  return measure_text(r.roc.auc, "%.3f") + " (" + r.roc_sweep + ")";
}

std::string best_text(const MethodResult& r) {
  const auto best = best_setting(r);
  if (!best) return "-";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.2f%% (%s %g)", best->score * 100, r.roc_sweep.c_str(), best->value);
  return buf;
}

double mev_per_s(const MethodResult& r) { return r.seconds > 0 ? static_cast<double>(r.events) / r.seconds / 1e6 : 0.0; }

}  // namespace

void print_labelled_tables(const std::vector<MethodResult>& results) {
  std::printf("\n%-28s %10s %10s %10s %10s %10s\n", "method", "TP", "FP", "TN", "FN", "accuracy");
  for (const auto& r : results)
    std::printf("%-28s %10llu %10llu %10llu %10llu %10s\n", r.name.c_str(), static_cast<unsigned long long>(r.confusion.tp),
                static_cast<unsigned long long>(r.confusion.fp), static_cast<unsigned long long>(r.confusion.tn),
                static_cast<unsigned long long>(r.confusion.fn), percent(measures(r.confusion).accuracy).c_str());
  std::printf("\n%-28s %6s %6s %6s %6s %6s %6s %9s %8s %7s %16s %20s %6s %8s\n", "method", "TPR", "TNR", "FPR", "F1", "SR", "NR", "SNR TP/FN",
              "outSNR", "SNR dB", "AUC (swept)", "best accuracy", "ESR", "Mev/s");
  for (const auto& r : results) {
    const Measures m = measures(r.confusion);
    std::printf("%-28s %6s %6s %6s %6s %6s %6s %9s %8s %7s %16s %20s %6s %8.2f\n", r.name.c_str(), measure_text(m.tpr, "%.3f").c_str(),
                measure_text(m.tnr, "%.3f").c_str(), measure_text(m.fpr, "%.3f").c_str(), measure_text(m.f1, "%.3f").c_str(), measure_text(m.sr, "%.3f").c_str(),
                measure_text(m.nr, "%.3f").c_str(), measure_text(m.paper_snr, "%.2f").c_str(), measure_text(m.out_snr, "%.2f").c_str(), measure_text(m.snr_db, "%.1f").c_str(),
                auc_text(r).c_str(), best_text(r).c_str(), measure_text(r.esr, "%.2f").c_str(), mev_per_s(r));
  }
}

void print_unlabelled_table(const std::vector<MethodResult>& results) {
  std::printf("\nno labels in the input: only what needs none (kept events, the ESR of the kept stream)\n");
  std::printf("\n%-28s %10s %8s %6s %9s\n", "method", "kept", "kept %", "ESR", "Mev/s");
  for (const auto& r : results)
    std::printf("%-28s %10llu %7.1f%% %6s %9.2f\n", r.name.c_str(), static_cast<unsigned long long>(r.kept),
                r.events ? 100.0 * static_cast<double>(r.kept) / static_cast<double>(r.events) : 0.0, measure_text(r.esr, "%.2f").c_str(), mev_per_s(r));
}

void print_group_tables(const std::vector<ResultGroup>& groups, const std::string& tuned_on) {
  if (groups.empty()) return;
  for (const bool auc : {false, true}) {
    if (auc) std::printf("\nAUC by group (score or parameter sweep):\n");
    else if (tuned_on.empty()) std::printf("\naccuracy by group (default setting / best setting of the sweep):\n");
    else std::printf("\naccuracy by group (default setting / the sweep's setting best on %s):\n", tuned_on.c_str());
    std::printf("%-28s", "method");
    for (const auto& g : groups) std::printf(" %15s", g.name.c_str());
    std::printf("\n");
    for (std::size_t m = 0; m < groups.front().results.size(); ++m) {
      std::printf("%-28s", groups.front().results[m].name.c_str());
      for (const auto& g : groups) {
        const MethodResult& r = g.results[m];
        std::string cell;
        if (auc) {
          cell = r.roc_sweep.empty() ? "-" : measure_text(r.roc.auc, "%.3f");
        } else {
          const Measure a = measures(r.confusion).accuracy;
          const auto best = best_setting(r);
          cell = (a ? measure_text(*a * 100, "%.1f") : "undefined") + (best ? " / " + measure_text(best->score * 100, "%.1f") : "");
        }
        std::printf(" %15s", cell.c_str());
      }
      std::printf("\n");
    }
  }
}

void print_best_filters(const std::vector<ResultGroup>& groups, const std::string& tuned_on) {
  if (groups.empty()) return;
  std::printf("\nthe best filter in each group, %s:\n", tuned_on.empty() ? "setting and all, on these very events" : ("setting and all, picked on " + tuned_on).c_str());
  std::printf("%-10s %-40s %10s %10s %10s\n", "group", "filter, setting", tuned_on.empty() ? "" : "where tuned", "accuracy", "model");
  for (const auto& g : groups) {
    const MethodResult* best = nullptr;
    std::optional<BestSetting> best_at;
    const MethodResult* model = nullptr;
    for (const auto& r : g.results) {
      if (r.roc_sweep == "score") model = &r;
      const auto b = best_setting(r);
      if (b && (!best_at || b->tune_score > best_at->tune_score)) best = &r, best_at = b;
    }
    if (!best) continue;
    char setting[160];
    std::snprintf(setting, sizeof setting, "%s %s=%g", best->name.c_str(), best->roc_sweep.c_str(), best_at->value);
    const Measure m = model ? measures(model->confusion).accuracy : Measure{};
    std::printf("%-10s %-40s %10s %10s %10s\n", g.name.c_str(), setting, tuned_on.empty() ? "" : measure_text(best_at->tune_score * 100, "%.2f").c_str(),
                measure_text(best_at->score * 100, "%.2f").c_str(), m ? measure_text(*m * 100, "%.2f").c_str() : "-");
  }
}

void print_notes(const std::vector<MethodResult>& results, const std::string& tuned_on) {
  std::printf("\nSR = TP/(TP+FP), NR = FN/(TN+FN), SNR = TP/FN as the paper defines them; outSNR = TP/FP; SNR dB = 10 log10(TP/FP).\n");
  std::printf("AUC: score = threshold sweep of the model; dt/period = parameter sweep of a rule filter (1/16 to 16 times its value);\n");
  if (tuned_on.empty()) std::printf("best accuracy: the sweep's best setting on these very events (an upper bound for the filter).\n");
  else std::printf("best accuracy: the sweep's setting best on %s, scored on these events (as a user tuning on that data would do).\n", tuned_on.c_str());
  std::printf("ESR (E-MLB) of the kept events, 30000-event slices. Mev/s: deciding the streams once on this machine");
  for (const auto& r : results)
    if (r.roc_sweep != "score" && !r.timed_as.empty()) {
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

void write_tables(const std::filesystem::path& dir, nlohmann::json j, const std::vector<ResultGroup>& groups, std::int64_t windows_start_us,
                  std::int64_t window_us) {
  const std::string csv_path = (dir / "eval.csv").string();
  std::ofstream csv(csv_path);
  csv << "group,method,settings,TP,FP,TN,FN,accuracy,SR,NR,SNR_paper,TPR,TNR,FPR,F1,outSNR,SNR_dB,AUC,AUC_swept,best_accuracy,best_setting,"
         "ESR,kept,events,seconds,Mev_per_s,timed_as,best_setting_tune_accuracy\n";
  const auto cell = [](const Measure& m) { return m ? measure_text(m, "%.6g") : std::string(); };  // empty cell: undefined
  std::ofstream windows(dir / "windows.csv");
  windows << "group,method,window_start_us,TP,FP,TN,FN,SR,NR\n";
  for (const auto& g : groups) {
    nlohmann::json jg;
    jg["group"] = g.name;
    for (const auto& r : g.results) {
      const Measures m = measures(r.confusion);
      const auto best = best_setting(r);
      csv << '"' << g.name << "\",\"" << r.name << "\",\"" << r.settings << "\"," << r.confusion.tp << ',' << r.confusion.fp << ','
          << r.confusion.tn << ',' << r.confusion.fn << ',' << cell(m.accuracy) << ',' << cell(m.sr) << ',' << cell(m.nr) << ','
          << cell(m.paper_snr) << ',' << cell(m.tpr) << ',' << cell(m.tnr) << ',' << cell(m.fpr) << ',' << cell(m.f1) << ','
          << cell(m.out_snr) << ',' << cell(m.snr_db) << ',' << cell(r.roc.auc) << ',' << r.roc_sweep << ','
          << (best ? cell(best->score) : "") << ',' << (best ? cell(best->value) : "") << ',' << cell(r.esr) << ',' << r.kept << ','
          << r.events << ',' << r.seconds << ',' << mev_per_s(r) << ",\"" << r.timed_as << "\"," << (best ? cell(best->tune_score) : "") << "\n";
      nlohmann::json jm;
      jm["method"] = r.name;
      jm["settings"] = r.settings;
      jm["confusion"] = {{"TP", r.confusion.tp}, {"FP", r.confusion.fp}, {"TN", r.confusion.tn}, {"FN", r.confusion.fn}};
      jm["measures"] = {{"accuracy", json_of(m.accuracy)}, {"balanced_accuracy", json_of(m.balanced_accuracy)}, {"SR", json_of(m.sr)}, {"NR", json_of(m.nr)},
                        {"SNR_paper", json_of(m.paper_snr)}, {"TPR", json_of(m.tpr)}, {"TNR", json_of(m.tnr)},
                        {"FPR", json_of(m.fpr)},           {"F1", json_of(m.f1)},   {"outSNR", json_of(m.out_snr)},
                        {"SNR_dB", json_of(m.snr_db)},     {"ESR", json_of(r.esr)}};
      jm["roc"] = {{"swept", r.roc_sweep}, {"auc", json_of(r.roc.auc)}, {"points", nlohmann::json::array()}};
      for (const auto& p : r.roc.points) jm["roc"]["points"].push_back({p.fpr, p.tpr});
      jm["sweep"] = nlohmann::json::array();
      for (std::size_t i = 0; i < r.sweep.size(); ++i)
        jm["sweep"].push_back({{"value", r.sweep_values[i]}, {"TP", r.sweep[i].tp}, {"FP", r.sweep[i].fp}, {"TN", r.sweep[i].tn}, {"FN", r.sweep[i].fn}});
      if (r.hot_events) jm["hot"] = {{"events", r.hot_events}, {"kept", r.hot_kept}};
      jm["kept"] = r.kept;
      jm["events"] = r.events;
      jm["seconds"] = r.seconds;
      jm["mev_per_s"] = mev_per_s(r);
      jm["timed_as"] = r.timed_as;
      jm["windows"] = nlohmann::json::array();
      for (std::size_t k = 0; k < r.windows.size(); ++k) {
        const Confusion& c = r.windows[k];
        const Measures w = measures(c);
        const std::int64_t start = windows_start_us + static_cast<std::int64_t>(k) * window_us;
        windows << '"' << g.name << "\",\"" << r.name << "\"," << start << ',' << c.tp << ',' << c.fp << ',' << c.tn << ',' << c.fn << ','
                << cell(w.sr) << ',' << cell(w.nr) << '\n';
        jm["windows"].push_back({{"start_us", start}, {"TP", c.tp}, {"FP", c.fp}, {"TN", c.tn}, {"FN", c.fn}, {"SR", json_of(w.sr)}, {"NR", json_of(w.nr)}});
      }
      jg["methods"].push_back(jm);
    }
    j["groups"].push_back(jg);
  }
  std::ofstream json(dir / "eval.json");
  json << j.dump(1) << '\n';
  if (!csv || !windows || !json) throw FormatError(csv_path, 0, "cannot write the tables into " + dir.string());
}

void write_roc_png(const std::filesystem::path& path, const std::vector<MethodResult>& results) {
  Chart roc{"ROC on the scored events", "FPR (noise kept)", "TPR (signal kept)", 0.0, 1.0, 0.0, 1.0, true, {}};
  for (const auto& r : results) {
    if (r.roc.points.empty()) continue;
    ChartSeries s{r.name + " (" + r.roc_sweep + ") AUC " + measure_text(r.roc.auc, "%.3f"), {}, {}, r.roc_sweep != "score", r.roc_sweep != "score"};
    for (const auto& p : r.roc.points) s.x.push_back(p.fpr), s.y.push_back(p.tpr);
    roc.series.push_back(std::move(s));
  }
  write_charts_png(path.string(), {roc});
}

void write_sr_nr_png(const std::filesystem::path& path, const std::vector<MethodResult>& results, std::int64_t windows_start_us,
                     std::int64_t window_us, std::int64_t t0_us) {
  const std::string ms = measure_text(static_cast<double>(window_us) / 1000.0, "%g");
  Chart sr{"SR = TP/(TP+FP) per " + ms + " ms window", "time since the first event (s)", "SR", std::nullopt, std::nullopt, 0.0, 1.0, false, {}};
  Chart nr{"NR = FN/(TN+FN) per " + ms + " ms window", "time since the first event (s)", "NR", std::nullopt, std::nullopt, 0.0, 1.0, false, {}};
  for (const auto& r : results) {
    ChartSeries s{r.name, {}, {}, false, false}, n{r.name, {}, {}, false, false};
    for (std::size_t k = 0; k < r.windows.size(); ++k) {
      const double t = static_cast<double>(windows_start_us - t0_us + static_cast<std::int64_t>(k) * window_us) / 1e6;
      const Measures m = measures(r.windows[k]);
      s.x.push_back(t), s.y.push_back(m.sr.value_or(NAN));
      n.x.push_back(t), n.y.push_back(m.nr.value_or(NAN));
    }
    sr.series.push_back(std::move(s));
    nr.series.push_back(std::move(n));
  }
  write_charts_png(path.string(), {sr, nr});
}

namespace {

nlohmann::json setting_json(const MethodResult& r, std::size_t i) {
  const Measures m = measures(r.sweep[i]);
  return {{"filter", r.name}, {"settings", r.settings}, {"swept", r.roc_sweep}, {"value", r.sweep_values[i]},
          {"score", json_of(pick_measure(r.sweep[i], r.pick_by))}, {"TPR", json_of(m.tpr)}, {"TNR", json_of(m.tnr)}, {"AUC", json_of(r.roc.auc)}};
}

std::optional<std::size_t> index_of(const MethodResult& r, double value) {
  for (std::size_t i = 0; i < r.sweep_values.size(); ++i)
    if (r.sweep_values[i] == value) return i;
  return std::nullopt;
}

}  // namespace

nlohmann::json transfer_summary(const std::vector<MethodResult>& results) {
  nlohmann::json j;
  const MethodResult* model = nullptr;
  const MethodResult *tuned = nullptr, *tuned_here = nullptr, *oracle = nullptr, *by_default = nullptr, *by_auc = nullptr;
  std::optional<BestSetting> tuned_at, tuned_here_at;
  std::size_t oracle_at = 0;
  Measure oracle_score, default_score;
  for (const auto& r : results) {
    if (r.roc_sweep == "score") {
      model = &r;
      continue;
    }
    if (!j.contains("measure")) j["measure"] = r.pick_by == PickBy::accuracy ? "accuracy" : "balanced accuracy";
    const Measure d = pick_measure(r.confusion, r.pick_by);
    if (d && (!default_score || *d > *default_score)) default_score = d, by_default = &r;
    if (r.roc.auc && (!by_auc || *r.roc.auc > *by_auc->roc.auc)) by_auc = &r;
    const auto b = best_setting(r);
    if (b && (!tuned_at || b->tune_score > tuned_at->tune_score)) tuned = &r, tuned_at = b;
    if (b && (!tuned_here_at || b->score > tuned_here_at->score)) tuned_here = &r, tuned_here_at = b;
    for (std::size_t i = 0; i < r.sweep.size(); ++i) {
      const Measure m = pick_measure(r.sweep[i], r.pick_by);
      if (m && (!oracle_score || *m > *oracle_score)) oracle_score = m, oracle = &r, oracle_at = i;
    }
  }
  if (model) {
    const Measures m = measures(model->confusion);
    j["model"] = {{"name", model->name},          {"settings", model->settings}, {"score", json_of(pick_measure(model->confusion, model->pick_by))},
                  {"TPR", json_of(m.tpr)},         {"TNR", json_of(m.tnr)},       {"AUC", json_of(model->roc.auc)},
                  {"hot_events", model->hot_events}, {"hot_removed", model->hot_events - model->hot_kept}};
    if (model->hot_events) j["model"]["hot_removed_share"] = static_cast<double>(model->hot_events - model->hot_kept) / static_cast<double>(model->hot_events);
  }
  const auto with_tune = [&](const MethodResult* r, const std::optional<BestSetting>& at) {
    nlohmann::json s = setting_json(*r, *index_of(*r, at->value));
    s["tune_score"] = at->tune_score;
    return s;
  };
  j["train_tuned"] = tuned ? with_tune(tuned, tuned_at) : nlohmann::json(nullptr);
  j["best_here_of_train_tuned"] = tuned_here ? with_tune(tuned_here, tuned_here_at) : nlohmann::json(nullptr);
  j["oracle"] = oracle ? setting_json(*oracle, oracle_at) : nlohmann::json(nullptr);
  if (by_default) {
    const Measures m = measures(by_default->confusion);
    j["best_default"] = {{"filter", by_default->name}, {"settings", by_default->settings}, {"score", json_of(default_score)}, {"TPR", json_of(m.tpr)}, {"TNR", json_of(m.tnr)}};
  }
  if (by_auc) j["highest_filter_auc"] = {{"filter", by_auc->name}, {"AUC", json_of(by_auc->roc.auc)}};
  if (model && model->roc.auc) {
    const Measure ms = pick_measure(model->confusion, model->pick_by);
    if (ms && tuned) j["margin_over_train_tuned"] = *ms - *pick_measure(tuned->sweep[*index_of(*tuned, tuned_at->value)], tuned->pick_by);
    if (ms && oracle) j["margin_over_oracle"] = *ms - *oracle_score;
    if (by_auc) j["auc_margin"] = *model->roc.auc - *by_auc->roc.auc;
  }
  return j;
}

void print_transfer_summary(const nlohmann::json& s) {
  const auto num = [](const nlohmann::json& v, double scale, const char* f) { return v.is_number() ? measure_text(v.get<double>() * scale, f) : std::string("-"); };
  const std::string measure = s.value("measure", std::string("measure"));
  std::printf("\nthe model against the filters tuned on %zu other streams (%s; a filter's setting = its swept parameter):\n", s["tuned_on"].size(), measure.c_str());
  if (s.contains("model")) {
    const auto& m = s["model"];
    std::printf("  %-36s %7s%%  TPR %s  TNR %s  AUC %s", "model", num(m["score"], 100, "%.2f").c_str(), num(m["TPR"], 1, "%.3f").c_str(),
                num(m["TNR"], 1, "%.3f").c_str(), num(m["AUC"], 1, "%.3f").c_str());
    if (m.contains("hot_removed_share")) std::printf("  hot-pixel events removed %s%% of %llu", num(m["hot_removed_share"], 100, "%.2f").c_str(),
                                                   static_cast<unsigned long long>(m["hot_events"].get<std::uint64_t>()));
    std::printf("\n");
  }
  const auto row = [&](const char* what, const nlohmann::json& f) {
    if (f.is_null()) return;
    char setting[200];
    std::snprintf(setting, sizeof setting, "%s %s=%g", f["filter"].get<std::string>().c_str(), f["swept"].get<std::string>().c_str(), f["value"].get<double>());
    std::printf("  %-36s %7s%%  TPR %s  TNR %s  AUC %s  %s%s\n", what, num(f["score"], 100, "%.2f").c_str(), num(f["TPR"], 1, "%.3f").c_str(),
                num(f["TNR"], 1, "%.3f").c_str(), num(f["AUC"], 1, "%.3f").c_str(), setting,
                f.contains("tune_score") ? (" (" + num(f["tune_score"], 100, "%.2f") + "% where tuned)").c_str() : "");
  };
  row("best filter tuned elsewhere", s["train_tuned"]);
  row("best here of the tuned filters", s["best_here_of_train_tuned"]);
  row("oracle: best filter and setting here", s["oracle"]);
  if (s.contains("best_default"))
    std::printf("  %-36s %7s%%  %s\n", "best filter at its default", num(s["best_default"]["score"], 100, "%.2f").c_str(),
                s["best_default"]["filter"].get<std::string>().c_str());
  if (s.contains("highest_filter_auc"))
    std::printf("  %-36s %8s  %s\n", "highest filter AUC", num(s["highest_filter_auc"]["AUC"], 1, "%.3f").c_str(), s["highest_filter_auc"]["filter"].get<std::string>().c_str());
  if (s.contains("margin_over_train_tuned"))
    std::printf("  model's margin: %+.2f points over the tuned filter, %+.2f over the oracle; AUC %+.3f\n", s["margin_over_train_tuned"].get<double>() * 100,
                s["margin_over_oracle"].get<double>() * 100, s.value("auc_margin", 0.0));
}

void write_transfer_roc_png(const std::filesystem::path& path, const std::vector<MethodResult>& results, const nlohmann::json& summary,
                            const std::string& title) {
  Chart roc{"ROC of " + title + ": the model and the filters tuned elsewhere and here", "FPR (noise kept)", "TPR (signal kept)", 0.0, 1.0, 0.0, 1.0, true, {}};
  std::vector<std::string> names;
  for (const char* key : {"train_tuned", "oracle"})
    if (summary.contains(key) && !summary[key].is_null()) names.push_back(summary[key]["filter"]);
  if (summary.contains("highest_filter_auc")) names.push_back(summary["highest_filter_auc"]["filter"]);
  const auto marker = [&](const std::string& name, const Confusion& c) {
    const Measures m = measures(c);
    roc.series.push_back({name, {m.fpr.value_or(NAN)}, {m.tpr.value_or(NAN)}, false, true});
  };
  for (const auto& r : results) {
    const bool is_model = r.roc_sweep == "score";
    if (!is_model && std::find(names.begin(), names.end(), r.name) == names.end()) continue;
    names.erase(std::remove(names.begin(), names.end(), r.name), names.end());
    ChartSeries curve{r.name + " AUC " + measure_text(r.roc.auc, "%.3f"), {}, {}, !is_model, false};
    for (const auto& p : r.roc.points) curve.x.push_back(p.fpr), curve.y.push_back(p.tpr);
    roc.series.push_back(std::move(curve));
    if (is_model) marker("  the model's decisions", r.confusion);
    for (const char* key : {"train_tuned", "oracle"})
      if (!summary[key].is_null() && summary[key]["filter"] == r.name)
        if (const auto i = index_of(r, summary[key]["value"].get<double>()))
          marker(std::string("  ") + (std::string(key) == "oracle" ? "oracle setting" : "tuned setting") + " of " + r.name, r.sweep[*i]);
  }
  write_charts_png(path.string(), {roc});
}

}  // namespace evd::app
