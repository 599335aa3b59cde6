// Trains the GNN-Transformer on graph samples (io/graph_dataset.hpp), by the paper's protocol:
// balanced samples, cross-entropy, Adam at learning rate 1e-3. A seeded tenth of the train split
// is held out for validation, which picks the epoch kept (early stopping on validation loss);
// the test split is never seen. Same seed, data and thread count: the same weights.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "io/graph_dataset.hpp"
#include "model/gnn_transformer.hpp"

namespace evd {

struct TrainConfig {
  ModelSpec spec;                     // quantities and layers; L, T and N_max come from the data
  int epochs = 40;
  int batch = 256;
  double learning_rate = 1e-3;
  std::uint64_t seed = 1;
  double validation_fraction = 0.1;   // of the train split
  int patience = 6;                   // epochs without a better validation loss before stopping
  double dropout = 0.1;               // nn.Transformer's default, in training only
  int threads = 1;                    // libtorch's intra-op threads
  // Each scene tag (a light level, a noise rate) weighs the same in the training and validation
  // loss, however many scenes and samples carry it; off: every sample weighs the same.
  bool weigh_tags = false;
};

struct EpochReport {
  int epoch = 0;  // from 1; losses and accuracies are weighted when weigh_tags is on
  double train_loss = 0, train_accuracy = 0, validation_loss = 0, validation_accuracy = 0, seconds = 0;
};

struct TrainResult {
  std::vector<EpochReport> epochs;
  int best_epoch = 0;
  TensorFile weights;  // the best epoch's, with the spec's metadata and the caller's
  std::size_t train_samples = 0, validation_samples = 0;
};

struct TrainCallbacks {
  std::function<void(std::int64_t done, std::int64_t total)> step;  // samples of this epoch
  std::function<void(const EpochReport&)> epoch;
};

// tag_balanced_weights (io/graph_dataset.hpp) as a tensor: what weigh_tags trains with.
torch::Tensor tag_weights(const GraphSamples& samples, int split);

// Throws std::invalid_argument when the data has too few train samples or of one class only.
TrainResult train_model(const GraphSamples& samples, const TrainConfig& config, const std::map<std::string, std::string>& metadata,
                        const TrainCallbacks& callbacks = {});

}  // namespace evd
