// `evdenoise model init`: a randomly initialised model file, for tests and benchmarks until a
// trained one exists; `evdenoise model info`: what a model file holds; `evdenoise model
// calibrate`: a model's noise calibration (model/noise_calibration.hpp) fitted on graph samples;
// `evdenoise model operating-point`: a model's decisions at a fixed threshold or at an operating
// point every stream sets for itself (stages/adaptive_threshold.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/command_homes.hpp"
#include "app/commands.hpp"
#include "app/sample_report.hpp"
#include "io/graph_dataset.hpp"
#include "model/gnn_transformer.hpp"
#include "stages/graph_sampling.hpp"
#include "stages/metrics.hpp"

namespace evd::app {
namespace {

// "TAG=FACTOR" arguments; the factor's value is checked where it is used.
std::map<std::string, double> parse_tag_weights(const std::vector<std::string>& args) {
  std::map<std::string, double> weights;
  for (const std::string& arg : args) {
    const std::size_t eq = arg.rfind('=');
    std::size_t used = 0;
    double factor = 0;
    try {
      if (eq != std::string::npos && eq > 0) factor = std::stod(arg.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (eq == std::string::npos || eq == 0 || used == 0 || used != arg.size() - eq - 1)
      throw CLI::ValidationError("--tag-weight", "'" + arg + "' is not TAG=FACTOR (for example 0.15lux=1.25)");
    if (!weights.emplace(arg.substr(0, eq), factor).second) throw CLI::ValidationError("--tag-weight", "tag '" + arg.substr(0, eq) + "' given twice");
  }
  return weights;
}

int run_calibrate(const std::string& in, const std::string& data, const std::string& out, bool weigh_tags, const std::vector<std::string>& tag_weights,
                  bool rate_only) {
  const std::map<std::string, double> emphasis = parse_tag_weights(tag_weights);
  const GnnTransformer network = GnnTransformer::load(in).with_calibration(std::nullopt);
  const GraphSamples samples = read_graph_samples(data);
  if (samples.noise_rate.empty()) throw CLI::ValidationError("--data", data + " has no noise rates (an older file: rebuild it with `evdenoise dataset build`)");
  const SupportCountParams support = rate_only ? SupportCountParams{} : SupportCountParams{samples.support_radius, samples.support_windows_us};
  std::vector<float> logit_diff, train_rate;
  const std::vector<float> before = score_graph_samples(network, samples, &logit_diff);
  std::vector<float> train_logit;
  std::vector<std::uint8_t> train_label, train_counts;
  const std::size_t windows = support.windows();
  for (std::size_t i = 0; i < samples.size(); ++i)
    if (samples.split[i] == 0) {
      train_logit.push_back(logit_diff[i]);
      train_rate.push_back(samples.noise_rate[i]);
      train_label.push_back(samples.label[i]);
      for (std::size_t d = 0; d < windows; ++d) train_counts.push_back(samples.support_counts[i * windows + d]);
    }
  const NoiseRateParams params{samples.noise_support_us, samples.noise_window_us};
  std::vector<double> weights;
  try {
    if (weigh_tags) weights = tag_balanced_weights(samples, 0, emphasis);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError("--tag-weight", data + ": " + e.what());
  }
  std::string emphasis_args;  // as given, so that the recorded command reruns exactly
  for (const std::string& arg : tag_weights) emphasis_args += " --tag-weight " + arg;
  const NoiseCalibration fit = fit_noise_calibration({train_logit, train_rate, train_label, train_counts, weights}, params, support);
  GnnTransformer calibrated = network.with_calibration(fit);
  TensorFile file = calibrated.tensors();
  file.metadata["calibrated_on"] = data;
  file.metadata["calibrated_with"] =
      "evdenoise model calibrate " + in + " --data " + data + (weigh_tags ? " --weigh-tags" : "") + emphasis_args + (rate_only ? " --rate-only" : "") + " --out " + out;
  write_safetensors(out, file);
  std::printf("calibrated %s on the %zu train samples of %s (noise rate: support %lld us, window %lld us)\n", in.c_str(), train_label.size(),
              data.c_str(), static_cast<long long>(params.support_us), static_cast<long long>(params.window_us));
  std::printf("z = %.4f l %+.4f u %+.4f l u %+.4f%s   (l: the network's logit difference, u = ln(rate + %.1f Hz))\n", fit.w[0], fit.w[1], fit.w[2], fit.w[3],
              windows > 0 ? " + sum_d (a_d[c_d] + b_d[c_d] u)" : "", NoiseCalibration::kRateOffsetHz);
  if (windows > 0) {
    std::printf("support counts c_d over %dx%d, windows", 2 * support.radius + 1, 2 * support.radius + 1);
    for (const auto w : support.windows_us) std::printf(" %lld", static_cast<long long>(w));
    std::printf(" us: a table of %zu numbers\n", fit.table.size());
  }
  std::printf("wrote %s\n\nbefore, the network alone:", out.c_str());
  report_split(network, samples, before, 1);
  const GnnTransformer reloaded = GnnTransformer::load(out);  // what the pipeline will load
  std::printf("\nafter, calibrated (the file written, read back):");
  const std::vector<float> after = score_graph_samples(reloaded, samples);
  report_split(reloaded, samples, after, 0);
  report_split(reloaded, samples, after, 1);
  return 0;
}

}  // namespace

Runner add_model_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("model", std::string(summary_of("model")));
  cmd->require_subcommand(1);
  auto* init = cmd->add_subcommand("init", "write a randomly initialised model (safetensors)");
  auto* info = cmd->add_subcommand("info", "print a model file's architecture and window");
  auto* calibrate = cmd->add_subcommand("calibrate", "fit a model's score to the stream's noise rate and the events' support counts on the train split of graph samples (beyond the paper)");
  auto* operating = cmd->add_subcommand("operating-point", "decide at the model's fixed threshold, or at an operating point each stream sets for itself from scored probes (beyond the paper)");
  struct Args {
    ModelSpec spec;
    std::uint64_t seed = 1;
    std::string out, in, data;
    bool weigh_tags = false, rate_only = false, adaptive = false;
    std::vector<std::string> emphasis;
    std::string mode = "adaptive";
    OperatingPointParams operating;
    double horizon_ms = 1000;
    double hot_bin_ms = 524.288;  // 2^19 us
    double threshold = -1;
  };
  auto a = std::make_shared<Args>();
  init->add_option("--quantities", a->spec.quantities, "EventConv quantities: 3, 4, 6 or 7")->check(CLI::IsMember({3, 4, 6, 7}))->capture_default_str();
  init->add_option("--layers", a->spec.layers, "encoder and decoder layers, 0..3 (Cases I-IV)")->check(CLI::Range(0, 3))->capture_default_str();
  init->add_flag("--polarity", a->spec.polarity, "one more quantity: whether a node has the event's polarity (beyond the paper)");
  init->add_option("--L", a->spec.L, "volume half-width, pixels")->capture_default_str();
  init->add_option("--T-us", a->spec.T_us, "volume depth, microseconds")->capture_default_str();
  init->add_option("--N-max", a->spec.N_max, "nodes per graph")->capture_default_str();
  init->add_option("--seed", a->seed, "random seed")->capture_default_str();
  init->add_option("OUT", a->out, "output .safetensors")->required();
  info->add_option("MODEL", a->in, "model .safetensors")->required();
  calibrate->add_option("MODEL", a->in, "model .safetensors (a calibration it has is replaced)")->required();
  calibrate->add_option("--data", a->data, "graph samples with noise rates, from `evdenoise dataset build`")->required();
  calibrate->add_option("--out", a->out, "the calibrated model to write (.safetensors)")->required();
  auto* weigh_tags = calibrate->add_flag("--weigh-tags", a->weigh_tags, "every scene tag (light level, noise rate) weighs the same in the fit, however many samples carry it");
  calibrate->add_option("--tag-weight", a->emphasis, "TAG=FACTOR: with --weigh-tags, the samples of this tag weigh FACTOR times another tag's in the fit (repeatable)")
      ->allow_extra_args(false)
      ->needs(weigh_tags);
  calibrate->add_flag("--rate-only", a->rate_only, "fit the noise rate's terms alone, without the samples' support counts");
  init->add_flag("--adaptive", a->adaptive, "decide at an adaptive operating point (default settings)");
  operating->add_option("MODEL", a->in, "model .safetensors")->required();
  operating->add_option("MODE", a->mode, "adaptive or fixed (at the model's threshold)")->check(CLI::IsMember({"adaptive", "fixed"}))->capture_default_str();
  operating->add_option("--probe-every", a->operating.probe_every, "a probe per this many events")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  operating->add_option("--horizon-ms", a->horizon_ms, "the memory of the score histograms, ms of stream time")->check(CLI::Range(0.001, 1e9))->capture_default_str();
  operating->add_option("--min-probes", a->operating.min_probes, "probes seen before the threshold adapts")->check(CLI::Range(1, 1 << 30))->capture_default_str();
  operating->add_option("--update-every", a->operating.update_every, "events between two updates of the threshold")->check(CLI::Range(1, 1 << 30))->capture_default_str();
  operating->add_option("--shift-cost", a->operating.shift_cost,
                        "what a cut pays per logit it moves from the model's threshold, in shares of all events (0: nothing)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  operating->add_flag("--shift-cost-by-noise", a->operating.shift_cost_by_noise,
                      "scale the shift cost by the stream's share of noise as the probes and events give it (full on a stream of noise)");
  operating->add_option("--shift-cost-noise-power", a->operating.noise_power,
                        "with --shift-cost-by-noise: the share of noise raised to this power first (1: the share itself)")
      ->check(CLI::Range(0.0, 64.0))
      ->capture_default_str();
  operating->add_option("--max-shift", a->operating.max_shift, "how many logits the cut may move from the model's threshold at most")
      ->check(CLI::Range(0.f, OperatingPointParams::kNoShiftLimit))
      ->capture_default_str();
  operating->add_option("--hot-memory-min", a->operating.hot_memory.min_removed,
                        "adaptive: a pixel with this many events removed by the model over its current and previous bin is held to be hot and "
                        "its events are removed (0: no hot-pixel memory)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  operating->add_option("--hot-memory-bin-ms", a->hot_bin_ms, "the hot-pixel memory's bin, ms of stream time")->check(CLI::Range(0.001, 1e6))->capture_default_str();
  operating->add_option("--hot-memory-share", a->operating.hot_memory.min_share,
                        "the hot-pixel memory holds a pixel to be hot only when the model removed at least this share of its events over the two bins")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  operating->add_option("--threshold", a->threshold,
                        "the fixed threshold (default: kept): the decision in MODE fixed, and on graph samples, which have no stream to adapt to")
      ->check(CLI::Range(0.0, 1.0));
  operating->add_option("--out", a->out, "the model to write (.safetensors)")->required();
  return [a, init, calibrate, operating]() {
    if (calibrate->parsed()) return run_calibrate(a->in, a->data, a->out, a->weigh_tags, a->emphasis, a->rate_only);
    if (operating->parsed()) {
      a->operating.horizon_us = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(a->horizon_ms * 1000)));
      a->operating.hot_memory.bin_us = std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(a->hot_bin_ms * 1000)));
      const GnnTransformer m = GnnTransformer::load(a->in).with_operating_point(a->mode == "adaptive" ? std::optional(a->operating) : std::nullopt);
      TensorFile file = m.tensors();
      if (a->threshold >= 0) file.metadata["threshold"] = std::to_string(a->threshold);
      file.metadata["operating_point_with"] = "evdenoise model operating-point " + a->in + " " + a->mode +
                                              (a->mode == "adaptive" ? " --probe-every " + std::to_string(a->operating.probe_every) + " --horizon-ms " +
                                                                           measure_text(a->horizon_ms, "%g") + " --min-probes " + std::to_string(a->operating.min_probes) +
                                                                           " --update-every " + std::to_string(a->operating.update_every) +
                                                                           " --shift-cost " + measure_text(a->operating.shift_cost, "%g") +
                                                                           (a->operating.shift_cost_by_noise ? " --shift-cost-by-noise" : "") +
                                                                           (a->operating.shift_cost_by_noise && a->operating.noise_power != 1
                                                                                ? " --shift-cost-noise-power " + measure_text(a->operating.noise_power, "%g")
                                                                                : std::string()) +
                                                                           " --max-shift " + measure_text(a->operating.max_shift, "%g") +
                                                                           (a->operating.hot_memory.on()
                                                                                ? " --hot-memory-min " + std::to_string(a->operating.hot_memory.min_removed) +
                                                                                      " --hot-memory-bin-ms " + measure_text(a->hot_bin_ms, "%g") +
                                                                                      " --hot-memory-share " + measure_text(a->operating.hot_memory.min_share, "%g")
                                                                                : "")
                                                                     : "") +
                                              (a->threshold >= 0 ? " --threshold " + measure_text(a->threshold, "%g") : "") + " --out " + a->out;
      write_safetensors(a->out, file);
      std::printf("wrote %s: %s\n", a->out.c_str(), GnnTransformer::load(a->out).spec().name().c_str());
      return 0;
    }
    if (init->parsed()) {
      if (a->adaptive) a->spec.operating_point = OperatingPointParams{};
      const GnnTransformer m = GnnTransformer::random(a->spec, a->seed);
      m.save(a->out);
      std::printf("wrote %s: %s, L %d, T %lld us, N_max %d, random (seed %llu)\n", a->out.c_str(), a->spec.name().c_str(), a->spec.L, static_cast<long long>(a->spec.T_us), a->spec.N_max, static_cast<unsigned long long>(a->seed));
      return 0;
    }
    const GnnTransformer m = GnnTransformer::load(a->in);
    const ModelSpec& s = m.spec();
    std::printf("%s: %s, L %d, T %lld us, N_max %d, threshold %.3f\n", a->in.c_str(), s.name().c_str(), s.L,
                static_cast<long long>(s.T_us), s.N_max, s.threshold);
    for (const auto& [k, v] : s.extra_metadata) std::printf("  %s: %s\n", k.c_str(), v.c_str());
    return 0;
  };
}

}  // namespace evd::app
