// Private to model/: the GNN-Transformer's forward pass on a GraphBatch, compiled once per
// instruction set (forward_pass.cpp as forward_baseline, forward_avx2 and forward_avx512), of
// which GnnTransformer::score() runs the widest the CPU has. Its weights are plain arrays and its
// parameters plain numbers, so that the per-ISA objects share no inline code with the rest of the
// program: an inline function compiled with AVX-512 and picked by the linker for everyone would
// stop the program on an older CPU (a test checks their symbols, tests/model/forward_pass_test.cpp).
#pragma once

#include <array>
#include <cstddef>
#include <string_view>
#include <vector>

#include "model/graph_batch.hpp"

namespace evd::forward {

struct Affine {
  std::vector<float> w;  // rows x cols, column-major
  std::vector<float> b;  // rows
  int rows = 0, cols = 0;
};
struct Norm {
  std::vector<float> gamma, beta;
};
struct EncoderLayer {
  Affine attention, ff1, ff2;  // attention: out_proj folded onto the value projection
  Norm norm1, norm2;
};
struct DecoderLayer {
  Affine self_attention, cross_attention, ff1, ff2;
  Norm norm1, norm2, norm3;
};

struct Weights {
  int quantities = 7;
  bool polarity = false;
  int width = 7;  // features of h and the transformer
  int n_max = 10;
  Affine eventconv, target, classifier;
  std::vector<EncoderLayer> encoder;  // as many as decoder layers; none: Case I
  std::vector<DecoderLayer> decoder;
  Norm encoder_norm, decoder_norm;
  // The noise calibration of the logit (model/noise_calibration.hpp), when `calibrated`.
  bool calibrated = false;
  std::array<float, 4> calibration_w{};
  float rate_offset_hz = 0;
  std::size_t calibration_windows = 0;  // support counts the calibration reads
  std::size_t support_row = 0;          // floats per window in support_table: 2 (max count + 1)
  std::vector<float> support_table;
  // The stream inputs (model/stream_inputs.hpp), when `stream_inputs`.
  bool stream_inputs = false;
  bool stream_graph = false;  // the graph's output also enters stream1, after the features
  std::size_t stream_windows = 0;
  Affine stream1, stream2;
  std::array<float, 256> log_count_plus_one{}, log_count_plus_half{};  // ln(1 + c), ln(c + 0.5)
  std::vector<float> chance_per_rate;  // lambda_d / r per window
};

// Where score() leaves its intermediate values, for tests: per event width values of h, and 2
// logits; null pointers: none.
struct TraceOut {
  float* h = nullptr;
  float* logits = nullptr;
};

using ScoreFunction = void (*)(const Weights&, const GraphBatch&, float* p_real, TraceOut trace, bool as_logit);

namespace forward_baseline { void score(const Weights&, const GraphBatch&, float*, TraceOut, bool); }
namespace forward_avx2 { void score(const Weights&, const GraphBatch&, float*, TraceOut, bool); }
namespace forward_avx512 { void score(const Weights&, const GraphBatch&, float*, TraceOut, bool); }

struct InstructionSet {
  std::string_view name;  // "avx512", "avx2", "baseline"
  ScoreFunction score;
  bool runs_here;  // this CPU has the instructions
};
// Every compiled instruction set, widest first.
std::vector<InstructionSet> instruction_sets();
// The widest one this CPU runs, or the one EVDENOISE_ISA names (checked: an error if this CPU
// cannot run it or it is not built).
const InstructionSet& chosen_instruction_set();

}  // namespace evd::forward
