// The GNN-Transformer of Alkendi et al.: EventConv (quantity subsets 3Q, 4Q, 6Q, 7Q) over an
// event's local-volume graph, an nn.Transformer with 0-3 encoder/decoder layers (the paper's
// Cases I-IV), and a two-class classifier (SYSTEM.md, The model).
//
// Promises: score() computes p(real) for every event of a batch with the batch as the vector
// dimension, in the widest instruction set the CPU has (model/forward_pass.hpp); an event's score
// depends only on its own graph, bit for bit, whatever the batch size or the event's position in
// it. Weights come from a safetensors file with PyTorch
// state_dict names, validated on load.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/forward_pass.hpp"
#include "model/graph_batch.hpp"
#include "model/measure_spec.hpp"
#include "model/noise_calibration.hpp"
#include "model/operating_point.hpp"
#include "model/stream_inputs.hpp"
#include "model/safetensors.hpp"

namespace evd {

struct ModelSpec {
  int quantities = 7;         // 3, 4, 6 or 7
  // Beyond the paper: one more quantity per node, 1 when its polarity is the event's, 0 when not
  // (metadata "polarity" = "1"; absent or "0" in the paper's models).
  bool polarity = false;
  // Beyond the paper: the feature width of the graph signature and the transformer (EventConv maps
  // the k quantities to this many kernels). 0 = k, the paper's (metadata "width" absent); 16 or 32.
  int embedding = 0;
  int layers = 2;             // encoder = decoder layers: 0 (Case I) .. 3 (Case IV)
  int L = 2;                  // the volume is (2L+1) x (2L+1) pixels
  std::int64_t T_us = 50'000; // and reaches T back in time
  int N_max = 10;             // nodes per graph, the event included
  float threshold = 0.5f;     // kept when p(real) >= threshold
  // Beyond the paper: p(real) recalibrated by the stream's noise rate and, with count terms, the
  // event's support counts, which score() then reads from GraphBatch::noise_rate and
  // ::support_counts (model/noise_calibration.hpp; metadata "noise_calibration", "support_*").
  std::optional<NoiseCalibration> calibration;
  // Beyond the paper: decisions at an operating point each stream sets for itself from scored
  // probes (stages/adaptive_threshold.hpp) instead of at `threshold` (metadata "operating_point").
  std::optional<OperatingPointParams> operating_point;
  // Beyond the paper: the stream context as inputs the network is trained with
  // (model/stream_inputs.hpp): its features pass two ReLU layers ("stream_inputs.linear1",
  // ".linear2") and join the transformer's output at the classifier (then [2, width + hidden]);
  // with StreamInputSpec::graph that output also enters their first layer.
  std::optional<StreamInputSpec> stream_inputs;
  std::map<std::string, std::string> extra_metadata;  // what trained it, etc.

  int inputs() const { return quantities + (polarity ? 1 : 0); }  // k: quantities per node
  MeasureSpec measures() const;  // what it reads beside its graph
  int width() const { return embedding > 0 ? embedding : inputs(); }  // features of h and the transformer
  // "7Q, 2 layers" (+ ", polarity") (+ ", width 16") (+ ", stream inputs") (+ ", noise-calibrated" (+ " with support counts"))
  // (+ ", adaptive operating point")
  std::string name() const;
};

class GnnTransformer {
 public:
  // Throws ModelError naming the file and the missing, misnamed, misshapen or non-finite tensor,
  // or the bad metadata.
  static GnnTransformer load(const std::string& path);
  // PyTorch-style random initialisation, for tests and benchmarks until a trained model exists.
  static GnnTransformer random(const ModelSpec& spec, std::uint64_t seed);
  static GnnTransformer from_tensors(const TensorFile& file, const std::string& origin);
  void save(const std::string& path) const;
  // The same network with another calibration (std::nullopt: none), its metadata to match.
  GnnTransformer with_calibration(const std::optional<NoiseCalibration>& calibration) const;
  // The same model deciding at another operating point (std::nullopt: its fixed threshold).
  GnnTransformer with_operating_point(const std::optional<OperatingPointParams>& operating_point) const;

  const ModelSpec& spec() const { return spec_; }
  const TensorFile& tensors() const { return tensors_; }
  const forward::Weights& weights() const { return weights_; }  // as the forward pass reads them

  // Intermediate values of score(), for tests: per event, width() values of h then 2 logits.
  struct Trace {
    std::vector<float> h, logits;
  };
  // Writes p(real) for events [0, batch.size) of `batch` into `p_real`, or with `as_logit` its
  // logit ln(p / (1 - p)), as exactly as the model computes it (a probability near 1 loses it).
  void score(const GraphBatch& batch, float* p_real, Trace* trace = nullptr, bool as_logit = false) const;

 private:
  void build_from_tensors(const std::string& origin);

  ModelSpec spec_;
  TensorFile tensors_;
  forward::Weights weights_;  // what the forward pass reads, built from tensors_
};

// The tensor names and shapes a model of `spec` has, in PyTorch state_dict naming.
std::map<std::string, std::vector<std::int64_t>> expected_tensors(const ModelSpec& spec);

}  // namespace evd
