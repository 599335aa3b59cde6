#include "model/gnn_transformer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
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
         (embedding > 0 ? ", width " + std::to_string(embedding) : "") + (stream_inputs ? ", stream inputs" : "") + (calibration ? ", noise-calibrated" : "") +
         (calibration && calibration->support.windows() > 0 ? " with support counts" : "") + (operating_point ? ", adaptive operating point" : "");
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
    add_linear(m, "stream_inputs.linear1", hidden, spec.stream_inputs->features());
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
  const auto pol = meta.find("polarity");
  if (pol != meta.end() && pol->second != "0" && pol->second != "1")
    throw ModelError(origin + ": metadata 'polarity' = '" + pol->second + "' is not 0 or 1");
  spec_.polarity = pol != meta.end() && pol->second == "1";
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
  support_table_.clear();
  if (spec_.calibration) support_table_.assign(spec_.calibration->table.begin(), spec_.calibration->table.end());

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
  const auto linear = [&](const std::string& name) { return Affine{matrix(name + ".weight"), vector(name + ".bias")}; };
  const auto norm = [&](const std::string& name) { return Norm{vector(name + ".weight"), vector(name + ".bias")}; };
  // With sequences of length 1 the attention weights are exactly 1: the block is its value
  // projection followed by its output projection, folded here into one affine map.
  const auto attention = [&](const std::string& name) {
    const Eigen::MatrixXf in = matrix(name + ".in_proj_weight");
    const Eigen::VectorXf in_b = vector(name + ".in_proj_bias");
    const Eigen::Index k = in.cols();
    const Eigen::MatrixXf wv = in.bottomRows(k);
    const Eigen::VectorXf bv = in_b.tail(k);
    const Affine out = linear(name + ".out_proj");
    return Affine{out.w * wv, out.w * bv + out.b};
  };
  eventconv_ = linear("eventconv.linear");
  classifier_ = linear("classifier");
  if (spec_.stream_inputs) {
    stream1_ = linear("stream_inputs.linear1");
    stream2_ = linear("stream_inputs.linear2");
    for (int c = 0; c < 256; ++c) {
      log_count_plus_one_[static_cast<std::size_t>(c)] = std::log(static_cast<float>(c) + 1.f);
      log_count_plus_half_[static_cast<std::size_t>(c)] = std::log(static_cast<float>(c) + 0.5f);
    }
    const SupportCountParams& support = spec_.stream_inputs->measures.support;
    chance_per_rate_.clear();
    for (const auto w : support.windows_us) chance_per_rate_.push_back(0.5f * static_cast<float>(support.max_count()) * static_cast<float>(w) * 1e-6f);
  }
  encoder_.clear();
  decoder_.clear();
  if (spec_.layers == 0) return;
  target_ = linear("target");
  for (int i = 0; i < spec_.layers; ++i) {
    const std::string e = prefix_of(i, "encoder");
    encoder_.push_back({attention(e + "self_attn"), linear(e + "linear1"), linear(e + "linear2"), norm(e + "norm1"), norm(e + "norm2")});
    const std::string d = prefix_of(i, "decoder");
    decoder_.push_back({attention(d + "self_attn"), attention(d + "multihead_attn"), linear(d + "linear1"), linear(d + "linear2"),
                        norm(d + "norm1"), norm(d + "norm2"), norm(d + "norm3")});
  }
  encoder_norm_ = norm("transformer.encoder.norm");
  decoder_norm_ = norm("transformer.decoder.norm");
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

// The forward pass runs on tiles of GraphBatch::kTile events: one fixed-size Eigen array per
// feature, so a whole tile's activations stay in vector registers from the node features to the
// logits, and every lane runs the same instructions (no scalar tail): an event's score does not
// depend on its neighbours in the batch. The number of quantities is a template parameter so
// that the small matrix products unroll completely.
namespace {

using Lane = Eigen::Array<float, GraphBatch::kTile, 1>;
template <int K>
using Tile = std::array<Lane, K>;

template <int In, int Out, typename W, typename B>
EIGEN_STRONG_INLINE void affine(const W& w, const B& b, const Tile<In>& x, Tile<Out>& y) {
  for (int i = 0; i < Out; ++i) {
    Lane acc = Lane::Constant(b[i]);
    for (int j = 0; j < In; ++j) acc += w(i, j) * x[static_cast<std::size_t>(j)];
    y[static_cast<std::size_t>(i)] = acc;
  }
}

// LayerNorm over the K features of each event (eps 1e-5, biased variance, as PyTorch).
template <int K, typename G>
EIGEN_STRONG_INLINE void layer_norm(const G& gamma, const G& beta, Tile<K>& x) {
  constexpr float inv_k = 1.f / static_cast<float>(K);  // a multiply: divisions are slow
  Lane mean = x[0];
  for (int j = 1; j < K; ++j) mean += x[static_cast<std::size_t>(j)];
  mean *= inv_k;
  Lane var = Lane::Zero();
  for (auto& v : x) {
    v -= mean;
    var += v.square();
  }
  const Lane inv = (var * inv_k + 1e-5f).rsqrt();
  for (int j = 0; j < K; ++j) x[static_cast<std::size_t>(j)] = x[static_cast<std::size_t>(j)] * inv * gamma[j] + beta[j];
}

EIGEN_STRONG_INLINE Lane sigmoid(const Lane& z) { return 1.f / (1.f + (-z).exp()); }

}  // namespace

template <int Q, bool P, int E>
// flatten: GCC leaves the layer helpers out of line otherwise, and their calls cost a third.
__attribute__((flatten)) void GnnTransformer::score_tiles(const GraphBatch& batch, float* p_real, Trace* trace, bool as_logit) const {
  constexpr int K = Q + (P ? 1 : 0);  // quantities per node; E: the width of h and the transformer
  const std::size_t stride = batch.capacity;
  const int n_max = batch.max_nodes;
  const auto load = [&](const std::vector<float>& f, int node, std::size_t first) {
    return Lane(Eigen::Map<const Lane>(f.data() + static_cast<std::size_t>(node) * stride + first));
  };
  for (std::size_t first = 0; first < batch.size; first += GraphBatch::kTile) {
    // Node counts; padding lanes count one node, so that nothing divides by zero.
    Lane n;
    for (std::size_t e = 0; e < GraphBatch::kTile; ++e) n[static_cast<Eigen::Index>(e)] = std::max<float>(1.f, batch.nodes[first + e]);
    const Lane inv_sqrt_n = n.rsqrt();
    const Lane x0 = load(batch.fx, 0, first), y0 = load(batch.fy, 0, first), t0 = load(batch.ft, 0, first);
    [[maybe_unused]] const Lane p0 = P ? load(batch.fp, 0, first) : Lane::Zero();
    Lane spread_x, spread_y, spread_t;  // |node 0 - mean| / sqrt(N), the 6Q/7Q quantities
    if constexpr (Q >= 6) {
      Lane mx = Lane::Zero(), my = Lane::Zero(), mt = Lane::Zero();
      for (int j = 0; j < n_max; ++j) {
        const Lane mask = (n > static_cast<float>(j)).template cast<float>();
        mx += mask * load(batch.fx, j, first);
        my += mask * load(batch.fy, j, first);
        mt += mask * load(batch.ft, j, first);
      }
      spread_x = (x0 - mx / n).abs() * inv_sqrt_n;
      spread_y = (y0 - my / n).abs() * inv_sqrt_n;
      spread_t = (t0 - mt / n).abs() * inv_sqrt_n;
    }
    // EventConv: h = (1/N_max) sum over the graph's nodes of sigmoid(A q_j + a).
    Tile<E> h;
    h.fill(Lane::Zero());
    Tile<K> q;
    Tile<E> z;
    for (int j = 0; j < n_max; ++j) {
      const Lane mask = (n > static_cast<float>(j)).template cast<float>();
      if (j > 0 && (mask == 0.f).all()) break;  // adding the masked zeros would change nothing
      const Lane dx = load(batch.fx, j, first) - x0, dy = load(batch.fy, j, first) - y0, dt = load(batch.ft, j, first) - t0;
      q[0] = dx;
      q[1] = dy;
      q[2] = dt;
      if constexpr (Q == 4) q[3] = (dx.square() + dy.square() + dt.square()).sqrt();
      if constexpr (Q >= 6) {
        q[3] = spread_x;
        q[4] = spread_y;
        q[5] = spread_t;
      }
      if constexpr (Q == 7) q[6] = (dx.square() + dy.square() + dt.square()).sqrt();
      if constexpr (P) q[Q] = 1.f - (load(batch.fp, j, first) - p0).abs();  // 1: the event's polarity
      affine<K, E>(eventconv_.w, eventconv_.b, q, z);
      for (int i = 0; i < E; ++i) h[static_cast<std::size_t>(i)] += mask * sigmoid(z[static_cast<std::size_t>(i)]);
    }
    const float inv_n_max = 1.f / static_cast<float>(spec_.N_max);
    for (auto& v : h) v *= inv_n_max;
    const std::size_t valid = std::min(GraphBatch::kTile, batch.size - first);
    if (trace)
      for (std::size_t e = 0; e < valid; ++e)
        for (int i = 0; i < E; ++i) trace->h[(first + e) * E + static_cast<std::size_t>(i)] = h[static_cast<std::size_t>(i)][static_cast<Eigen::Index>(e)];

    // The two sub-blocks of every nn.Transformer layer (norm_first = False):
    // x = norm(x + f(input)), and x = norm(x + linear2(relu(linear1(x)))).
    Tile<E> a;
    const auto add_and_norm = [&](const Affine& f, const Tile<E>& input, const Norm& nm, Tile<E>& x) {
      affine<E, E>(f.w, f.b, input, a);
      for (int i = 0; i < E; ++i) x[static_cast<std::size_t>(i)] += a[static_cast<std::size_t>(i)];
      layer_norm<E>(nm.gamma, nm.beta, x);
    };
    const auto feed_forward = [&](const Affine& ff1, const Affine& ff2, const Norm& nm, Tile<E>& x) {
      Tile<2 * E> wide;
      affine<E, 2 * E>(ff1.w, ff1.b, x, wide);
      for (auto& v : wide) v = v.max(0.f);
      affine<2 * E, E>(ff2.w, ff2.b, wide, a);
      for (int i = 0; i < E; ++i) x[static_cast<std::size_t>(i)] += a[static_cast<std::size_t>(i)];
      layer_norm<E>(nm.gamma, nm.beta, x);
    };
    Tile<E> out = h;
    if (spec_.layers > 0) {
      Tile<E> memory = h;
      for (const auto& layer : encoder_) {
        add_and_norm(layer.attention, memory, layer.norm1, memory);
        feed_forward(layer.ff1, layer.ff2, layer.norm2, memory);
      }
      layer_norm<E>(encoder_norm_.gamma, encoder_norm_.beta, memory);
      affine<E, E>(target_.w, target_.b, h, out);
      for (const auto& layer : decoder_) {
        add_and_norm(layer.self_attention, out, layer.norm1, out);
        add_and_norm(layer.cross_attention, memory, layer.norm2, out);
        feed_forward(layer.ff1, layer.ff2, layer.norm3, out);
      }
      layer_norm<E>(decoder_norm_.gamma, decoder_norm_.beta, out);
    }
    Tile<2> logits;
    affine<E, 2>(classifier_.w, classifier_.b, out, logits);
    if (spec_.stream_inputs) add_stream_inputs(batch, first, logits);
    if (trace)
      for (std::size_t e = 0; e < valid; ++e)
        for (std::size_t i = 0; i < 2; ++i) trace->logits[2 * (first + e) + i] = logits[i][static_cast<Eigen::Index>(e)];
    // softmax(logits)[1] = 1 / (1 + exp(l0 - l1))
    Lane minus_z = logits[0] - logits[1];
    if (spec_.calibration) {
      const auto& w = spec_.calibration->w;
      const Lane l = -minus_z;
      const Lane u = (Lane(Eigen::Map<const Lane>(batch.noise_rate.data() + first)).max(0.f) + static_cast<float>(NoiseCalibration::kRateOffsetHz)).log();
      minus_z = -(static_cast<float>(w[0]) * l + static_cast<float>(w[1]) * u + static_cast<float>(w[2]) * l * u + static_cast<float>(w[3]));
      // The count terms: a table lookup per event and window, a gather that lanes cannot share.
      const std::size_t windows = spec_.calibration->support.windows();
      if (windows > 0) {
        const std::size_t row = 2 * static_cast<std::size_t>(spec_.calibration->support.max_count() + 1);
        for (std::size_t d = 0; d < windows; ++d) {
          const std::uint8_t* counts = batch.support_counts.data() + d * batch.capacity + first;
          const float* table = support_table_.data() + d * row;
          for (std::size_t e = 0; e < GraphBatch::kTile; ++e) {
            const auto i = static_cast<Eigen::Index>(e);
            const float* entry = table + 2 * std::min<std::size_t>(counts[e], row / 2 - 1);
            minus_z[i] -= entry[0] + entry[1] * u[i];
          }
        }
      }
    }
    const Lane p = as_logit ? Lane(-minus_z) : Lane(1.f / (1.f + minus_z.exp()));
    for (std::size_t e = 0; e < valid; ++e) p_real[first + e] = p[static_cast<Eigen::Index>(e)];
  }
}

// The stream inputs' contribution to the logits of one tile: their features through two ReLU
// layers, into the classifier's columns after the transformer's.
namespace {

// y = relu(W x + b) for 16 events at a time; H outputs, or any number with H = 0.
template <int H>
EIGEN_STRONG_INLINE void dense_relu_tiles(const Eigen::MatrixXf& w, const Eigen::VectorXf& b, const Lane* x, Lane* y) {
  if constexpr (H > 0) {
    // A fixed width: the H sums in vector registers for the whole pass over the inputs (an array
    // of Eigen lanes stays in memory, and each multiply-add then waits on a store).
    using V = float __attribute__((vector_size(4 * GraphBatch::kTile)));
    static_assert(sizeof(V) == sizeof(Lane));
    V acc[H];
#pragma GCC unroll 64
    for (int i = 0; i < H; ++i) acc[i] = V{} + b[i];
    for (Eigen::Index j = 0; j < w.cols(); ++j) {
      const float* column = w.data() + j * H;
      V xj;
      std::memcpy(&xj, x[j].data(), sizeof(V));
#pragma GCC unroll 64
      for (int i = 0; i < H; ++i) acc[i] += column[i] * xj;
    }
#pragma GCC unroll 64
    for (int i = 0; i < H; ++i) {
      const V r = acc[i] > 0.f ? acc[i] : V{};
      std::memcpy(y[i].data(), &r, sizeof(V));
    }
  } else {
    for (Eigen::Index i = 0; i < w.rows(); ++i) y[i] = Lane::Constant(b[i]);
    for (Eigen::Index j = 0; j < w.cols(); ++j) {
      const float* column = w.data() + j * w.rows();
      for (Eigen::Index i = 0; i < w.rows(); ++i) y[i] += column[i] * x[j];
    }
    for (Eigen::Index i = 0; i < w.rows(); ++i) y[i] = y[i].max(0.f);
  }
}

}  // namespace

void GnnTransformer::add_stream_inputs(const GraphBatch& batch, std::size_t first, std::array<Eigen::Array<float, GraphBatch::kTile, 1>, 2>& logits) const {
  using L = Eigen::Array<float, GraphBatch::kTile, 1>;
  using Counts = Eigen::Array<std::uint8_t, GraphBatch::kTile, 1>;
  const StreamInputSpec& in = *spec_.stream_inputs;
  const auto lane = [&](const std::vector<float>& v) -> L { return L(Eigen::Map<const L>(v.data() + first)).max(0.f); };
  // stream_features() computed with fewer logarithms, the same numbers up to rounding (the parity
  // tests hold it to libtorch's): a count's ln(1 + c) and ln(c + 0.5) come from tables, so that
  // only ln(lambda + 0.5) is left per window. Fixed arrays on the stack: this runs once per 16
  // events, where an allocation would cost more than the arithmetic.
  const std::size_t D = in.measures.support.windows();
  std::array<L, StreamInputSpec::kMaxFeatures> x;
  const L rate = lane(batch.noise_rate);
  x[0] = (rate + 0.1f).log();
  x[1] = (lane(batch.event_rate) + 0.1f).log();
  for (std::size_t d = 0; d < D; ++d) {
    const Counts c = Eigen::Map<const Counts>(batch.support_counts.data() + d * batch.capacity + first);
    for (Eigen::Index e = 0; e < static_cast<Eigen::Index>(GraphBatch::kTile); ++e) {
      x[2 + d][e] = log_count_plus_one_[c[e]];
      x[2 + D + d][e] = log_count_plus_half_[c[e]];
    }
    x[2 + D + d] -= (rate * chance_per_rate_[d] + 0.5f).log();
  }
  x[2 + 2 * D] = (lane(batch.activity_own) + 1.f).log();
  x[3 + 2 * D] = x[2 + 2 * D] - (lane(batch.activity_around) + 1.f).log();
  std::array<L, StreamInputSpec::kMaxHidden> first_layer, second_layer;
  // Input by input across all outputs (each column of the column-major weights read in order),
  // at a width known at compile time where it can be.
  const auto layer = [&](const Affine& f, const L* input, L* y) {
    switch (f.w.rows()) {
      case 8: return dense_relu_tiles<8>(f.w, f.b, input, y);
      case 16: return dense_relu_tiles<16>(f.w, f.b, input, y);
      case 32: return dense_relu_tiles<32>(f.w, f.b, input, y);
      default: return dense_relu_tiles<0>(f.w, f.b, input, y);
    }
  };
  layer(stream1_, x.data(), first_layer.data());
  layer(stream2_, first_layer.data(), second_layer.data());
  const Eigen::Index hidden = stream2_.w.rows(), width = classifier_.w.cols() - hidden;
  for (std::size_t k = 0; k < 2; ++k)
    for (Eigen::Index h = 0; h < hidden; ++h) logits[k] += classifier_.w(static_cast<Eigen::Index>(k), width + h) * second_layer[static_cast<std::size_t>(h)];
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
  if (trace) {
    trace->h.resize(batch.size * static_cast<std::size_t>(spec_.width()));
    trace->logits.resize(2 * batch.size);
  }
  switch (spec_.embedding) {
    case 16: return score_with_width<16>(batch, p_real, trace, as_logit);
    case 32: return score_with_width<32>(batch, p_real, trace, as_logit);
    default: return score_with_width<0>(batch, p_real, trace, as_logit);
  }
}

template <int E>
void GnnTransformer::score_with_width(const GraphBatch& batch, float* p_real, Trace* trace, bool as_logit) const {
  // E = 0: the paper's width, k, which depends on the subset.
  switch (spec_.quantities * 2 + (spec_.polarity ? 1 : 0)) {
    case 6: return score_tiles<3, false, E ? E : 3>(batch, p_real, trace, as_logit);
    case 7: return score_tiles<3, true, E ? E : 4>(batch, p_real, trace, as_logit);
    case 8: return score_tiles<4, false, E ? E : 4>(batch, p_real, trace, as_logit);
    case 9: return score_tiles<4, true, E ? E : 5>(batch, p_real, trace, as_logit);
    case 12: return score_tiles<6, false, E ? E : 6>(batch, p_real, trace, as_logit);
    case 13: return score_tiles<6, true, E ? E : 7>(batch, p_real, trace, as_logit);
    case 14: return score_tiles<7, false, E ? E : 7>(batch, p_real, trace, as_logit);
    default: return score_tiles<7, true, E ? E : 8>(batch, p_real, trace, as_logit);
  }
}

}  // namespace evd
