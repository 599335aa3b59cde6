#include "app/sample_report.hpp"

#include <cstdio>
#include <map>
#include <string>

#include "stages/metrics.hpp"

namespace evd::app {

void report_split(const GnnTransformer& model, const GraphSamples& samples, const std::vector<float>& p, int split) {
  std::map<std::string, Confusion> by_tag;
  Confusion all;
  std::vector<float> scores;
  std::vector<std::uint8_t> labels;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (samples.split[i] != split) continue;
    const bool real = samples.label[i] == kReal, kept = p[i] >= model.spec().threshold;
    all.add(real, kept);
    const auto& scene = samples.scenes.at(samples.scene[i]);
    by_tag[scene.tag.empty() ? scene.path : scene.tag].add(real, kept);
    scores.push_back(p[i]);
    labels.push_back(samples.label[i]);
  }
  std::printf(split == 1 ? "\ntest split (never seen in training), threshold %.2f:\n" : "\ntrain split (validation hold-out included), threshold %.2f:\n",
              static_cast<double>(model.spec().threshold));
  std::printf("%-24s %8s %8s %8s %8s %10s\n", "scenes", "TP", "FP", "TN", "FN", "accuracy");
  for (const auto& [tag, c] : by_tag)
    std::printf("%-24s %8llu %8llu %8llu %8llu %10s\n", tag.c_str(), static_cast<unsigned long long>(c.tp), static_cast<unsigned long long>(c.fp),
                static_cast<unsigned long long>(c.tn), static_cast<unsigned long long>(c.fn), percent(measures(c).accuracy).c_str());
  std::printf("%-24s %8llu %8llu %8llu %8llu %10s\n", "all", static_cast<unsigned long long>(all.tp), static_cast<unsigned long long>(all.fp),
              static_cast<unsigned long long>(all.tn), static_cast<unsigned long long>(all.fn), percent(measures(all).accuracy).c_str());
  const Roc roc = roc_from_scores(scores, labels);
  std::printf("AUC (score sweep) %s\n", roc.auc ? std::to_string(*roc.auc).c_str() : "undefined");
}

}  // namespace evd::app
