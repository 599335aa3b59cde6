// What `evdenoise eval` prints and writes from its results: the paper's table, the field's
// measures with each method's throughput and best setting, per-group accuracy and AUC (scene
// tags of a graph-sample file), CSV and JSON, the ROC chart and SR/NR over time.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pipeline/evaluation.hpp"

namespace evd::app {

// The results of every method on one group of scored events ("all", or a scene tag).
struct ResultGroup {
  std::string name;
  std::vector<MethodResult> results;
};

void print_labelled_tables(const std::vector<MethodResult>& results);
void print_unlabelled_table(const std::vector<MethodResult>& results);
// Accuracy (default setting / best setting of the sweep) and AUC of every method in every group.
// `tuned_on` names the events the best settings were picked on ("the train split"); empty: the
// scored events themselves.
void print_group_tables(const std::vector<ResultGroup>& groups, const std::string& tuned_on = "");
// Per group, the filter and setting with the best accuracy where it was tuned, and its accuracy
// on the scored events; beside it, the model's.
void print_best_filters(const std::vector<ResultGroup>& groups, const std::string& tuned_on = "");
void print_notes(const std::vector<MethodResult>& results, const std::string& tuned_on = "");

// eval.csv (a row per group and method) and eval.json (`header` plus every method of every group
// with its ROC points and, given `windows_start_us`, its windows; windows.csv likewise).
void write_tables(const std::filesystem::path& dir, nlohmann::json header, const std::vector<ResultGroup>& groups,
                  std::int64_t windows_start_us, std::int64_t window_us);
void write_roc_png(const std::filesystem::path& path, const std::vector<MethodResult>& results);

// The model against filters tuned elsewhere (eval --tune-from), by each result's pick measure: the
// model's measure, TPR, TNR, AUC and hot-pixel events removed; the filter and setting best where
// tuned (highest tune score), scored here; the best here among the filters at their tuned settings;
// the oracle (the filter and setting best here); the best filter at its default setting; the highest
// filter AUC; and the model's margins over them. Fields are null where undefined.
nlohmann::json transfer_summary(const std::vector<MethodResult>& results);
void print_transfer_summary(const nlohmann::json& summary);
// The ROC of the model and of the filters the summary names, each filter's tuned and oracle
// settings marked, and the model's operating point.
void write_transfer_roc_png(const std::filesystem::path& path, const std::vector<MethodResult>& results, const nlohmann::json& summary,
                            const std::string& title);
// SR and NR per window; times on the x axis from `t0_us`.
void write_sr_nr_png(const std::filesystem::path& path, const std::vector<MethodResult>& results, std::int64_t windows_start_us,
                     std::int64_t window_us, std::int64_t t0_us);

}  // namespace evd::app
