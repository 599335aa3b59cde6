// The GNN-Transformer in libtorch, for training: the same architecture, parameter names and
// feature maths as the Eigen model (SYSTEM.md, The model), so that its weights export to the
// safetensors file the pipeline loads, and so that it serves as an independent oracle for the
// Eigen forward pass. Built only when libtorch is found.
#pragma once

#include <torch/torch.h>

#include "io/graph_dataset.hpp"
#include "model/gnn_transformer.hpp"

namespace evd {

// A batch of graphs as tensors: node features and polarities [B, N_max] (polarity zeros when
// the samples have none), node counts [B], labels [B], each sample's weight in a loss [B] (ones
// unless the trainer sets them), and the stream measures (noise and event rate, pixel activity and
// its neighbours' [B], support counts [B, D]; zeros where the samples have none).
struct GraphTensors {
  torch::Tensor fx, fy, ft, fp, nodes, labels, weights;
  torch::Tensor noise_rate, event_rate, own, around, counts;
  std::int64_t size() const { return nodes.size(0); }
  GraphTensors index(const torch::Tensor& rows) const;
};
// The samples of `samples` whose split is `split` (0 train, 1 test), or all with split < 0.
GraphTensors to_tensors(const GraphSamples& samples, int split = -1);

class TorchGnnTransformerImpl : public torch::nn::Module {
 public:
  TorchGnnTransformerImpl(const ModelSpec& spec, double dropout);
  // Two logits per graph, [B, 2]: index 1 is "real".
  torch::Tensor forward(const GraphTensors& graphs);
  // The quantities q [B, N_max, k] and the graph signature h [B, width], for tests.
  torch::Tensor quantities(const GraphTensors& graphs) const;
  torch::Tensor signature(const GraphTensors& graphs);

  const ModelSpec& spec() const { return spec_; }
  // Parameters under their safetensors names, with the spec's metadata and `metadata` added.
  TensorFile export_tensors(const std::map<std::string, std::string>& metadata) const;
  // Copies weights from an Eigen model of the same spec (e.g. loaded from a file).
  void import_tensors(const TensorFile& file);

 private:
  ModelSpec spec_;
  torch::nn::Sequential eventconv_{nullptr};  // "eventconv.linear"
  torch::nn::Linear target_{nullptr}, classifier_{nullptr};
  torch::nn::Sequential stream_inputs_{nullptr};  // "stream_inputs.linear1", ".linear2", each followed by a ReLU
  torch::nn::Transformer transformer_{nullptr};
};
TORCH_MODULE(TorchGnnTransformer);

}  // namespace evd
