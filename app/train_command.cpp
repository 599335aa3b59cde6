// `evdenoise-train --data DATASET --out MODEL` (or `evdenoise train ...`): trains the
// GNN-Transformer with libtorch on a graph-sample file, exports the weights the pipeline loads,
// and reports the test split as the Eigen model scores it (the file that was written, read back).
// Built when libtorch is found.
#include <cmath>
#include <cstdio>
#include <map>
#include <spdlog/spdlog.h>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/sample_report.hpp"
#include "io/graph_dataset.hpp"
#include "model/training/trainer.hpp"
#include "stages/graph_sampling.hpp"

namespace evd::app {
namespace {

// The source commit this program was built from, as git sees it now ("unknown" without git).
std::string source_commit() {
  std::FILE* pipe = popen("git -C '" EVD_SOURCE_DIR "' describe --always --dirty --abbrev=12 2>/dev/null", "r");
  if (!pipe) return "unknown";
  char buf[128] = {0};
  const bool read = std::fgets(buf, sizeof buf, pipe) != nullptr;
  pclose(pipe);
  std::string s = read ? buf : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r')) s.pop_back();
  return s.empty() ? "unknown" : s;
}

}  // namespace

Runner add_train_options(CLI::App& cmd) {
  struct Args {
    std::string data, out;
    TrainConfig config;
    bool stream_inputs = false, stream_graph = false, adaptive = false;
    int stream_hidden = 16;
  };
  auto a = std::make_shared<Args>();
  cmd.add_option("--data", a->data, "graph samples from `evdenoise dataset build`")->required();
  cmd.add_option("--out", a->out, "the model file to write (.safetensors)")->required();
  cmd.add_option("--quantities", a->config.spec.quantities, "EventConv quantities: 3, 4, 6 or 7")->check(CLI::IsMember({3, 4, 6, 7}))->capture_default_str();
  cmd.add_option("--layers", a->config.spec.layers, "encoder = decoder layers: 0 (Case I) .. 3 (Case IV)")->check(CLI::Range(0, 3))->capture_default_str();
  cmd.add_flag("--polarity", a->config.spec.polarity, "one more quantity: whether a node has the event's polarity (beyond the paper)");
  cmd.add_option("--width", a->config.spec.embedding, "features of the graph signature and the transformer: 16 or 32 (0: k, the paper's; beyond the paper)")
      ->check(CLI::IsMember({0, 16, 32}))
      ->capture_default_str();
  cmd.add_flag("--stream-inputs", a->stream_inputs,
                "also the stream context as inputs: noise and event rate, support counts, pixel activity, as the samples carry them (beyond the paper)");
  cmd.add_option("--stream-hidden", a->stream_hidden, "units of the two layers the stream inputs pass")->check(CLI::Range(1, 64))->capture_default_str();
  cmd.add_flag("--stream-graph", a->stream_graph, "the graph's output also enters the stream inputs' first layer (with --stream-inputs)")->needs("--stream-inputs");
  cmd.add_flag("--adaptive", a->adaptive, "the model file decides at an adaptive operating point (default settings; beyond the paper)");
  cmd.add_flag("--weigh-tags", a->config.weigh_tags, "every scene tag (light level, noise rate) weighs the same in the loss, however many samples carry it");
  cmd.add_option("--epochs", a->config.epochs, "at most this many passes over the train split")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd.add_option("--batch", a->config.batch, "samples per step")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  cmd.add_option("--lr", a->config.learning_rate, "Adam's learning rate")->check(CLI::Range(1e-7, 1.0))->capture_default_str();
  cmd.add_option("--seed", a->config.seed, "initial weights, validation hold-out, shuffling and dropout")->capture_default_str();
  cmd.add_option("--patience", a->config.patience, "stop after this many epochs without a better validation loss")->check(CLI::Range(1, 100000))->capture_default_str();
  cmd.add_option("--dropout", a->config.dropout, "transformer dropout while training")->check(CLI::Range(0.0, 0.9))->capture_default_str();
  cmd.add_option("--threads", a->config.threads, "libtorch threads (the result depends on it)")->check(CLI::Range(1, 256))->capture_default_str();
  return [a]() {
    const GraphSamples samples = read_graph_samples(a->data);
    if (a->stream_inputs) {
      if (samples.noise_rate.empty() || samples.event_rate.empty() || samples.activity.empty() || samples.support_windows_us.empty())
        throw CLI::ValidationError("--stream-inputs", a->data + " lacks rates, activity or support counts (rebuild it with `evdenoise dataset build`)");
      StreamInputSpec in;
      in.hidden = a->stream_hidden;
      in.graph = a->stream_graph;
      in.measures.noise_rate = in.measures.event_rate = true;
      in.measures.rate = {samples.noise_support_us, samples.noise_window_us};
      in.measures.support = {samples.support_radius, samples.support_windows_us};
      in.measures.activity_bin_us = samples.activity_bin_us;
      in.measures.activity_floor_us = samples.activity_floor_us;
      a->config.spec.stream_inputs = in;
    }
    if (a->adaptive) a->config.spec.operating_point = OperatingPointParams{};
    std::size_t train = 0;
    for (const auto s : samples.split) train += s == 0;
    std::printf("data        %s: %zu samples (%zu train, %zu test), %zu scenes, L %d, T %lld us, N_max %d\n", a->data.c_str(), samples.size(), train,
                samples.size() - train, samples.scenes.size(), samples.L, static_cast<long long>(samples.T_us), samples.N_max);
    std::printf("model       %s (Case %s)\n", a->config.spec.name().c_str(),
                std::vector<std::string>{"I", "II", "III", "IV"}[static_cast<std::size_t>(a->config.spec.layers)].c_str());
    const std::string commit = source_commit();
    const std::string command = "evdenoise train --data " + a->data + " --quantities " + std::to_string(a->config.spec.quantities) + " --layers " +
                                std::to_string(a->config.spec.layers) + (a->config.spec.polarity ? " --polarity" : "") +
                                (a->config.spec.embedding > 0 ? " --width " + std::to_string(a->config.spec.embedding) : "") +
                                (a->stream_inputs ? " --stream-inputs --stream-hidden " + std::to_string(a->stream_hidden) : "") +
                                (a->stream_graph ? " --stream-graph" : "") + (a->adaptive ? " --adaptive" : "") +
                                (a->config.weigh_tags ? " --weigh-tags" : "") + " --epochs " + std::to_string(a->config.epochs) + " --batch " +
                                std::to_string(a->config.batch) + " --lr " + std::to_string(a->config.learning_rate) + " --seed " +
                                std::to_string(a->config.seed) + " --patience " + std::to_string(a->config.patience) + " --dropout " +
                                std::to_string(a->config.dropout) + " --threads " + std::to_string(a->config.threads);
    std::string scenes;
    for (const auto& s : samples.scenes) scenes += (scenes.empty() ? "" : " ") + s.path + (s.tag.empty() ? "" : "@" + s.tag);
    const std::map<std::string, std::string> metadata = {
        {"trained_on", a->data}, {"trained_scenes", scenes}, {"trained_with", command}, {"trained_commit", commit}, {"trainer", "evdenoise train (libtorch)"}};
    std::unique_ptr<Progress> progress;
    int epoch = 1;
    TrainCallbacks callbacks;
    callbacks.step = [&](std::int64_t done, std::int64_t total) {
      if (!progress) progress = std::make_unique<Progress>("epoch " + std::to_string(epoch), static_cast<std::uint64_t>(total), "samples");
      progress->update(static_cast<std::uint64_t>(done), static_cast<std::uint64_t>(done));
    };
    callbacks.epoch = [&](const EpochReport& r) {
      progress.reset();
      std::printf("epoch %3d   train loss %.4f acc %.2f%%   validation loss %.4f acc %.2f%%   %.1f s\n", r.epoch, r.train_loss, 100 * r.train_accuracy,
                  r.validation_loss, 100 * r.validation_accuracy, r.seconds);
      std::fflush(stdout);
      ++epoch;
    };
    const TrainResult result = train_model(samples, a->config, metadata, callbacks);
    std::printf("kept epoch %d of %zu (lowest validation loss; %zu train, %zu validation samples)\n", result.best_epoch, result.epochs.size(),
                result.train_samples, result.validation_samples);
    write_safetensors(a->out, result.weights);
    const GnnTransformer model = GnnTransformer::load(a->out);  // what the pipeline will load
    std::printf("wrote       %s (commit %s)\n", a->out.c_str(), commit.c_str());
    const std::vector<float> p = score_graph_samples(model, samples);
    report_split(model, samples, p, 0);
    report_split(model, samples, p, 1);
    return 0;
  };
}

}  // namespace evd::app
