#include "model/gnn_transformer.hpp"

#include "model/metadata.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <random>

namespace evd {
namespace {

std::string prefix_of(int i, const char* stack) { return std::string("transformer.") + stack + ".layers." + std::to_string(i) + "."; }

void add_linear(std::map<std::string, std::vector<std::int64_t>>& m, const std::string& name, std::int64_t out, std::int64_t in) {
  m[name + ".weight"] = {out, in};
  m[name + ".bias"] = {out};
}
void add_norm(std::map<std::string, std::vector<std::int64_t>>& m, const std::string& name, std::int64_t k) {
  m[name + ".weight"] = {k};
  m[name + ".bias"] = {k};
}
void add_attention(std::map<std::string, std::vector<std::int64_t>>& m, const std::string& name, std::int64_t k) {
  m[name + ".in_proj_weight"] = {3 * k, k};
  m[name + ".in_proj_bias"] = {3 * k};
  add_linear(m, name + ".out_proj", k, k);
}

int parse_int(const std::map<std::string, std::string>& meta, const std::string& key, const std::string& origin) {
  const auto it = meta.find(key);
  if (it == meta.end()) throw ModelError(origin + ": metadata '" + key + "' is missing");
  try {
    std::size_t used = 0;
    const long long v = std::stoll(it->second, &used);
    if (used != it->second.size()) throw std::invalid_argument("trailing");
    if (v < -(1LL << 40) || v > (1LL << 40)) throw std::out_of_range("range");
    return static_cast<int>(v);
  } catch (const std::exception&) {
    throw ModelError(origin + ": metadata '" + key + "' = '" + it->second + "' is not an integer");
  }
}

}  // namespace

std::string ModelSpec::name() const {
  return std::to_string(quantities) + "Q, " + std::to_string(layers) + " layer" + (layers == 1 ? "" : "s") + (polarity ? ", polarity" : "") +
         (embedding > 0 ? ", width " + std::to_string(embedding) : "") + (stream_inputs ? (stream_inputs->graph ? ", stream inputs with the graph" : ", stream inputs") : "") + (calibration ? ", noise-calibrated" : "") +
         (calibration && calibration->support.windows() > 0 ? " with support counts" : "") + (operating_point ? ", adaptive operating point" : "") +
         (operating_point && operating_point->hot_memory.on() ? " with a hot-pixel memory" : "");
}

MeasureSpec ModelSpec::measures() const {
  MeasureSpec m;
  if (stream_inputs) m = stream_inputs->measures;
  if (calibration) {
    if (stream_inputs && (m.rate != calibration->rate || (calibration->support.windows() > 0 && m.support != calibration->support)))
      throw std::invalid_argument("a calibration measured otherwise than the model's stream inputs");
    m.noise_rate = true;
    m.rate = calibration->rate;
    // A calibration by the rate alone takes no counts, but the stream inputs may.
    if (calibration->support.windows() > 0 || !stream_inputs) m.support = calibration->support;
  }
  return m;
}

std::map<std::string, std::vector<std::int64_t>> expected_tensors(const ModelSpec& spec) {
  const std::int64_t k = spec.width();
  std::map<std::string, std::vector<std::int64_t>> m;
  add_linear(m, "eventconv.linear", k, spec.inputs());
  const std::int64_t hidden = spec.stream_inputs ? spec.stream_inputs->hidden : 0;
  add_linear(m, "classifier", 2, k + hidden);
  if (spec.stream_inputs) {
    add_linear(m, "stream_inputs.linear1", hidden, spec.stream_inputs->first_layer_inputs(static_cast<int>(k)));
    add_linear(m, "stream_inputs.linear2", hidden, hidden);
  }
  if (spec.layers == 0) return m;
  add_linear(m, "target", k, k);
  for (int i = 0; i < spec.layers; ++i) {
    const std::string e = prefix_of(i, "encoder");
    add_attention(m, e + "self_attn", k);
    add_linear(m, e + "linear1", 2 * k, k);
    add_linear(m, e + "linear2", k, 2 * k);
    add_norm(m, e + "norm1", k);
    add_norm(m, e + "norm2", k);
    const std::string d = prefix_of(i, "decoder");
    add_attention(m, d + "self_attn", k);
    add_attention(m, d + "multihead_attn", k);
    add_linear(m, d + "linear1", 2 * k, k);
    add_linear(m, d + "linear2", k, 2 * k);
    add_norm(m, d + "norm1", k);
    add_norm(m, d + "norm2", k);
    add_norm(m, d + "norm3", k);
  }
  add_norm(m, "transformer.encoder.norm", k);
  add_norm(m, "transformer.decoder.norm", k);
  return m;
}

GnnTransformer GnnTransformer::load(const std::string& path) { return from_tensors(read_safetensors(path), path); }

GnnTransformer GnnTransformer::from_tensors(const TensorFile& file, const std::string& origin) {
  GnnTransformer m;
  m.tensors_ = file;
  m.build_from_tensors(origin);
  return m;
}

void GnnTransformer::build_from_tensors(const std::string& origin) {
  const auto& meta = tensors_.metadata;
  spec_.quantities = parse_int(meta, "quantities", origin);
  spec_.layers = parse_int(meta, "layers", origin);
  spec_.L = parse_int(meta, "L", origin);
  spec_.T_us = parse_int(meta, "T_us", origin);
  spec_.N_max = parse_int(meta, "N_max", origin);
  spec_.embedding = meta.count("width") ? parse_int(meta, "width", origin) : 0;
  if (spec_.embedding != 0 && spec_.embedding != 16 && spec_.embedding != 32)
    throw ModelError(origin + ": metadata 'width' must be 16 or 32 (absent: the paper's k), not " + std::to_string(spec_.embedding));
  const auto th = meta.find("threshold");
  if (th == meta.end()) throw ModelError(origin + ": metadata 'threshold' is missing");
  try {
    spec_.threshold = std::stof(th->second);
  } catch (const std::exception&) {
    throw ModelError(origin + ": metadata 'threshold' = '" + th->second + "' is not a number");
  }
  const int q = spec_.quantities;
  if (q != 3 && q != 4 && q != 6 && q != 7) throw ModelError(origin + ": metadata 'quantities' must be 3, 4, 6 or 7, not " + std::to_string(q));
  if (spec_.layers < 0 || spec_.layers > 3) throw ModelError(origin + ": metadata 'layers' must be 0..3, not " + std::to_string(spec_.layers));
  if (spec_.L < 1 || spec_.L > 16) throw ModelError(origin + ": metadata 'L' must be 1..16");
  if (spec_.T_us < 1) throw ModelError(origin + ": metadata 'T_us' must be positive");
  if (spec_.N_max < 1 || spec_.N_max > 64) throw ModelError(origin + ": metadata 'N_max' must be 1..64");
  if (!(spec_.threshold >= 0.f && spec_.threshold <= 1.f)) throw ModelError(origin + ": metadata 'threshold' must be in [0, 1]");
  try {
    spec_.polarity = metadata_flag(meta, "polarity");
    spec_.calibration = NoiseCalibration::from_metadata(meta);
    spec_.operating_point = OperatingPointParams::from_metadata(meta);
    spec_.stream_inputs = StreamInputSpec::from_metadata(meta);
    if (spec_.calibration && spec_.stream_inputs) (void)spec_.measures();  // the two must agree on how they are measured
  } catch (const std::invalid_argument& e) {
    throw ModelError(origin + ": " + e.what());
  }
  static const char* const kSpecKeys[] = {"quantities", "layers", "L", "T_us", "N_max", "threshold", "polarity", "width"};
  const auto& calibration_keys = NoiseCalibration::metadata_keys();
  const auto& operating_keys = OperatingPointParams::metadata_keys();
  const auto& stream_keys = StreamInputSpec::metadata_keys();
  const auto listed = [](const std::vector<std::string>& keys, const std::string& key) { return std::find(keys.begin(), keys.end(), key) != keys.end(); };
  spec_.extra_metadata.clear();
  for (const auto& [key, value] : meta)
    if (std::find(std::begin(kSpecKeys), std::end(kSpecKeys), key) == std::end(kSpecKeys) && !listed(calibration_keys, key) &&
        !listed(operating_keys, key) && !listed(stream_keys, key))
      spec_.extra_metadata[key] = value;

  const auto expected = expected_tensors(spec_);
  for (const auto& [name, shape] : expected) {
    const auto it = tensors_.tensors.find(name);
    if (it == tensors_.tensors.end()) throw ModelError(origin + ": tensor '" + name + "' is missing");
    if (it->second.shape != shape) {
      std::string want, got;
      for (auto d : shape) want += (want.empty() ? "" : "x") + std::to_string(d);
      for (auto d : it->second.shape) got += (got.empty() ? "" : "x") + std::to_string(d);
      throw ModelError(origin + ": tensor '" + name + "' has shape [" + got + "], expected [" + want + "]");
    }
    for (std::size_t i = 0; i < it->second.data.size(); ++i)
      if (!std::isfinite(it->second.data[i]))
        throw ModelError(origin + ": tensor '" + name + "' element " + std::to_string(i) + " is not finite");
  }
  for (const auto& [name, t] : tensors_.tensors)
    if (!expected.count(name)) throw ModelError(origin + ": unexpected tensor '" + name + "' for a " + std::to_string(q) + "Q model with " +
                                                std::to_string(spec_.layers) + " layers");

  const auto matrix = [&](const std::string& name) {
    const Tensor& t = tensors_.tensors.at(name);
    return Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(t.data.data(), t.shape[0], t.shape[1]).eval();
  };
  const auto vector = [&](const std::string& name) {
    const Tensor& t = tensors_.tensors.at(name);
    return Eigen::Map<const Eigen::VectorXf>(t.data.data(), t.shape[0]).eval();
  };
  const auto plain = [](const Eigen::MatrixXf& w, const Eigen::VectorXf& b) {  // column-major, as the forward pass reads it
    return forward::Affine{std::vector<float>(w.data(), w.data() + w.size()), std::vector<float>(b.data(), b.data() + b.size()),
                           static_cast<int>(w.rows()), static_cast<int>(w.cols())};
  };
  const auto linear = [&](const std::string& name) { return plain(matrix(name + ".weight"), vector(name + ".bias")); };
  const auto norm = [&](const std::string& name) {
    const Tensor& g = tensors_.tensors.at(name + ".weight");
    const Tensor& b = tensors_.tensors.at(name + ".bias");
    return forward::Norm{g.data, b.data};
  };
  // With sequences of length 1 the attention weights are exactly 1: the block is its value
  // projection followed by its output projection, folded here into one affine map.
  const auto attention = [&](const std::string& name) {
    const Eigen::MatrixXf in = matrix(name + ".in_proj_weight");
    const Eigen::VectorXf in_b = vector(name + ".in_proj_bias");
    const Eigen::Index k = in.cols();
    const Eigen::MatrixXf wv = in.bottomRows(k);
    const Eigen::VectorXf bv = in_b.tail(k);
    const Eigen::MatrixXf out_w = matrix(name + ".out_proj.weight");
    const Eigen::VectorXf out_b = vector(name + ".out_proj.bias");
    return plain(out_w * wv, out_w * bv + out_b);
  };
  forward::Weights& w = weights_;
  w = forward::Weights{};
  w.quantities = spec_.quantities;
  w.polarity = spec_.polarity;
  w.width = spec_.width();
  w.n_max = spec_.N_max;
  w.eventconv = linear("eventconv.linear");
  w.classifier = linear("classifier");
  if (spec_.calibration) {
    w.calibrated = true;
    for (std::size_t i = 0; i < 4; ++i) w.calibration_w[i] = static_cast<float>(spec_.calibration->w[i]);
    w.rate_offset_hz = static_cast<float>(NoiseCalibration::kRateOffsetHz);
    w.calibration_windows = spec_.calibration->support.windows();
    w.support_row = 2 * static_cast<std::size_t>(spec_.calibration->support.max_count() + 1);
    w.support_table.assign(spec_.calibration->table.begin(), spec_.calibration->table.end());
  }
  if (spec_.stream_inputs) {
    w.stream_inputs = true;
    w.stream_graph = spec_.stream_inputs->graph;
    w.stream1 = linear("stream_inputs.linear1");
    w.stream2 = linear("stream_inputs.linear2");
    for (int c = 0; c < 256; ++c) {
      w.log_count_plus_one[static_cast<std::size_t>(c)] = std::log(static_cast<float>(c) + 1.f);
      w.log_count_plus_half[static_cast<std::size_t>(c)] = std::log(static_cast<float>(c) + 0.5f);
    }
    const SupportCountParams& support = spec_.stream_inputs->measures.support;
    w.stream_windows = support.windows();
    for (const auto window : support.windows_us)
      w.chance_per_rate.push_back(0.5f * static_cast<float>(support.max_count()) * static_cast<float>(window) * 1e-6f);
  }
  if (spec_.layers == 0) return;
  w.target = linear("target");
  for (int i = 0; i < spec_.layers; ++i) {
    const std::string e = prefix_of(i, "encoder");
    w.encoder.push_back({attention(e + "self_attn"), linear(e + "linear1"), linear(e + "linear2"), norm(e + "norm1"), norm(e + "norm2")});
    const std::string d = prefix_of(i, "decoder");
    w.decoder.push_back({attention(d + "self_attn"), attention(d + "multihead_attn"), linear(d + "linear1"), linear(d + "linear2"),
                         norm(d + "norm1"), norm(d + "norm2"), norm(d + "norm3")});
  }
  w.encoder_norm = norm("transformer.encoder.norm");
  w.decoder_norm = norm("transformer.decoder.norm");
}

GnnTransformer GnnTransformer::random(const ModelSpec& spec, std::uint64_t seed) {
  TensorFile file;
  std::mt19937_64 rng(seed);
  for (const auto& [name, shape] : expected_tensors(spec)) {
    Tensor t;
    t.shape = shape;
    t.data.resize(static_cast<std::size_t>(t.elements()));
    const bool norm = name.find("norm") != std::string::npos;
    const bool bias = name.size() > 4 && name.compare(name.size() - 4, 4, "bias") == 0;
    if (norm) {
      std::fill(t.data.begin(), t.data.end(), bias ? 0.f : 1.f);
    } else {
      // nn.Linear's default: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for weight and bias; the
      // transformer's matrices Xavier-uniform, its attention biases zero, as PyTorch sets them.
      const bool in_transformer = name.rfind("transformer.", 0) == 0;
      const std::int64_t fan_in = bias ? expected_tensors(spec).at(name.substr(0, name.size() - 4) + "weight").back() : shape.back();
      float bound = 1.f / std::sqrt(static_cast<float>(fan_in));
      if (in_transformer && !bias) bound = std::sqrt(6.f / static_cast<float>(shape[0] + shape[1]));
      if (in_transformer && name.find("attn") != std::string::npos && bias) bound = 0.f;
      std::uniform_real_distribution<float> u(-bound, bound);
      for (auto& v : t.data) v = bound > 0 ? u(rng) : 0.f;
    }
    file.tensors[name] = std::move(t);
  }
  file.metadata = {{"quantities", std::to_string(spec.quantities)}, {"layers", std::to_string(spec.layers)},
                   {"L", std::to_string(spec.L)}, {"T_us", std::to_string(spec.T_us)},
                   {"N_max", std::to_string(spec.N_max)}, {"threshold", std::to_string(spec.threshold)},
                   {"trained_on", "nothing: random initialisation, seed " + std::to_string(seed)}};
  if (spec.polarity) file.metadata["polarity"] = "1";
  if (spec.embedding > 0) file.metadata["width"] = std::to_string(spec.embedding);
  if (spec.calibration) spec.calibration->to_metadata(file.metadata);
  if (spec.operating_point) spec.operating_point->to_metadata(file.metadata);
  if (spec.stream_inputs) spec.stream_inputs->to_metadata(file.metadata);
  for (const auto& [k, v] : spec.extra_metadata) file.metadata[k] = v;
  return from_tensors(file, "random model");
}

void GnnTransformer::save(const std::string& path) const { write_safetensors(path, tensors_); }

GnnTransformer GnnTransformer::with_calibration(const std::optional<NoiseCalibration>& calibration) const {
  TensorFile file = tensors_;
  for (const auto& key : NoiseCalibration::metadata_keys()) file.metadata.erase(key);
  if (calibration) calibration->to_metadata(file.metadata);
  return from_tensors(file, calibration ? "calibrated model" : "uncalibrated model");
}

GnnTransformer GnnTransformer::with_operating_point(const std::optional<OperatingPointParams>& operating_point) const {
  TensorFile file = tensors_;
  for (const auto& key : OperatingPointParams::metadata_keys()) file.metadata.erase(key);
  if (operating_point) operating_point->to_metadata(file.metadata);
  return from_tensors(file, operating_point ? "model with an adaptive operating point" : "model with a fixed threshold");
}

void GnnTransformer::score(const GraphBatch& batch, float* p_real, Trace* trace, bool as_logit) const {
  if (batch.size == 0) return;
  if (batch.capacity % GraphBatch::kTile != 0 || batch.max_nodes != spec_.N_max)
    throw std::invalid_argument("score: a batch of " + std::to_string(batch.max_nodes) + " nodes per graph for a model of " + std::to_string(spec_.N_max));
  if (spec_.stream_inputs && batch.support_windows != spec_.stream_inputs->measures.support.windows())
    throw std::invalid_argument("score: a batch with " + std::to_string(batch.support_windows) + " support counts per event for a model whose stream inputs take " +
                                std::to_string(spec_.stream_inputs->measures.support.windows()));
  if (spec_.calibration && batch.support_windows != spec_.calibration->support.windows() && !spec_.stream_inputs)
    throw std::invalid_argument("score: a batch with " + std::to_string(batch.support_windows) + " support counts per event for a model calibrated with " +
                                std::to_string(spec_.calibration->support.windows()));
  forward::TraceOut out;
  if (trace) {
    trace->h.resize(batch.size * static_cast<std::size_t>(spec_.width()));
    trace->logits.resize(2 * batch.size);
    out = {trace->h.data(), trace->logits.data()};
  }
  forward::chosen_instruction_set().score(weights_, batch, p_real, out, as_logit);
}

}  // namespace evd
