#include "model/training/trainer.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include "model/training/torch_model.hpp"

namespace evd {

namespace {

torch::Tensor per_sample_loss(const torch::Tensor& logits, const torch::Tensor& labels) {
  return torch::nn::functional::cross_entropy(logits, labels, torch::nn::functional::CrossEntropyFuncOptions().reduction(torch::kNone));
}

struct Pass {
  double loss = 0, accuracy = 0;
};

Pass evaluate(TorchGnnTransformer& model, const GraphTensors& data, int batch, bool weighted) {
  torch::NoGradGuard no_grad;
  model->eval();
  double loss = 0, correct = 0;
  for (std::int64_t i = 0; i < data.size(); i += batch) {
    const std::int64_t n = std::min<std::int64_t>(batch, data.size() - i);
    const GraphTensors b = data.index(torch::arange(i, i + n));
    const torch::Tensor logits = model->forward(b);
    const torch::Tensor right = logits.argmax(1) == b.labels;
    if (weighted) {
      loss += (per_sample_loss(logits, b.labels) * b.weights).sum().item<double>();
      correct += (right.to(torch::kFloat) * b.weights).sum().item<double>();
    } else {
      loss += torch::nn::functional::cross_entropy(logits, b.labels, torch::nn::functional::CrossEntropyFuncOptions().reduction(torch::kSum)).item<double>();
      correct += right.sum().item<double>();
    }
  }
  const double total = weighted ? data.weights.sum().item<double>() : static_cast<double>(data.size());
  return {loss / total, correct / total};
}

}  // namespace

torch::Tensor tag_weights(const GraphSamples& samples, int split) {
  const std::vector<double> weights = tag_balanced_weights(samples, split);
  torch::Tensor w = torch::empty({static_cast<std::int64_t>(weights.size())});
  auto a = w.accessor<float, 1>();
  for (std::size_t i = 0; i < weights.size(); ++i) a[static_cast<std::int64_t>(i)] = static_cast<float>(weights[i]);
  return w;
}

TrainResult train_model(const GraphSamples& samples, const TrainConfig& config, const std::map<std::string, std::string>& metadata,
                        const TrainCallbacks& callbacks) {
  torch::manual_seed(config.seed);
  torch::set_num_threads(config.threads);
  ModelSpec spec = config.spec;
  spec.L = samples.L;
  spec.T_us = samples.T_us;
  spec.N_max = samples.N_max;

  if (spec.polarity && samples.p.empty()) throw std::invalid_argument("a polarity model needs samples with polarity (an older file: rebuild it)");
  if (spec.stream_inputs) {
    if (samples.noise_rate.empty() || samples.event_rate.empty() || samples.activity.empty() || samples.support_windows_us.empty())
      throw std::invalid_argument("a model with stream inputs needs samples with rates, pixel activity and support counts (rebuild them)");
    MeasureSpec& m = spec.stream_inputs->measures;  // as the samples were measured
    m.noise_rate = m.event_rate = true;
    m.rate = {samples.noise_support_us, samples.noise_window_us};
    m.support = {samples.support_radius, samples.support_windows_us};
    m.activity_bin_us = samples.activity_bin_us;
    m.activity_floor_us = samples.activity_floor_us;
  }
  GraphTensors train_split = to_tensors(samples, 0);
  if (config.weigh_tags) train_split.weights = tag_weights(samples, 0);
  if (train_split.size() < 20) throw std::invalid_argument("training needs at least 20 train samples, the data has " + std::to_string(train_split.size()));
  const torch::Tensor order = torch::randperm(train_split.size(), torch::kInt64);
  const auto held_out = static_cast<std::int64_t>(std::llround(static_cast<double>(train_split.size()) * config.validation_fraction));
  const GraphTensors validation = train_split.index(order.narrow(0, 0, std::max<std::int64_t>(1, held_out)));
  const GraphTensors train = train_split.index(order.narrow(0, held_out, train_split.size() - held_out));
  const double real_share = train.labels.to(torch::kFloat).mean().item<double>();
  if (real_share == 0 || real_share == 1) throw std::invalid_argument("training needs real and noise samples");

  TorchGnnTransformer model(spec, config.dropout);
  torch::optim::Adam optimiser(model->parameters(), torch::optim::AdamOptions(config.learning_rate));
  TrainResult result;
  result.train_samples = static_cast<std::size_t>(train.size());
  result.validation_samples = static_cast<std::size_t>(validation.size());
  double best_loss = INFINITY;
  std::vector<torch::Tensor> best;
  for (int epoch = 1; epoch <= config.epochs; ++epoch) {
    const auto start = std::chrono::steady_clock::now();
    model->train();
    const torch::Tensor shuffled = torch::randperm(train.size(), torch::kInt64);
    for (std::int64_t i = 0; i < train.size(); i += config.batch) {
      const std::int64_t n = std::min<std::int64_t>(config.batch, train.size() - i);
      const GraphTensors b = train.index(shuffled.narrow(0, i, n));
      optimiser.zero_grad();
      const torch::Tensor logits = model->forward(b);
      // Unweighted, the plain mean as before, so that models trained without --weigh-tags (the
      // shipped one) retrain to the same bits.
      const torch::Tensor loss = config.weigh_tags ? (per_sample_loss(logits, b.labels) * b.weights).sum() / b.weights.sum()
                                                   : torch::nn::functional::cross_entropy(logits, b.labels);
      loss.backward();
      optimiser.step();
      if (callbacks.step) callbacks.step(i + n, train.size());
    }
    EpochReport r;
    r.epoch = epoch;
    const Pass t = evaluate(model, train, 4096, config.weigh_tags), v = evaluate(model, validation, 4096, config.weigh_tags);
    r.train_loss = t.loss, r.train_accuracy = t.accuracy, r.validation_loss = v.loss, r.validation_accuracy = v.accuracy;
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.epochs.push_back(r);
    if (callbacks.epoch) callbacks.epoch(r);
    if (v.loss < best_loss) {
      best_loss = v.loss;
      result.best_epoch = epoch;
      best.clear();
      for (const auto& p : model->parameters()) best.push_back(p.detach().clone());
    } else if (epoch - result.best_epoch >= config.patience) {
      break;
    }
  }
  {
    torch::NoGradGuard no_grad;
    auto params = model->parameters();
    for (std::size_t i = 0; i < params.size(); ++i) params[i].copy_(best[i]);
  }
  auto meta = metadata;
  meta["best_epoch"] = std::to_string(result.best_epoch);
  meta["epochs_run"] = std::to_string(result.epochs.size());
  result.weights = model->export_tensors(meta);
  return result;
}

}  // namespace evd
