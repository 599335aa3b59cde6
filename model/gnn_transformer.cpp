#include "model/gnn_transformer.hpp"

#include <cmath>
#include <random>

namespace evd {
namespace {

using Rows = Eigen::Array<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using RowVec = Eigen::Array<float, 1, Eigen::Dynamic>;

// Transcendental functions take different code paths in SIMD lanes and in a scalar tail; padding
// every batch to a whole number of lanes keeps an event's score independent of its position.
constexpr std::size_t kLanePadding = 16;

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

// y = W x + b over all columns, row by row so that each row is one vector operation over the batch.
void affine(const Eigen::MatrixXf& w, const Eigen::VectorXf& b, const Rows& x, Rows& y) {
  y.resize(w.rows(), x.cols());
  for (Eigen::Index i = 0; i < w.rows(); ++i) {
    y.row(i).setConstant(b[i]);
    for (Eigen::Index j = 0; j < w.cols(); ++j) y.row(i) += w(i, j) * x.row(j);
  }
}

// LayerNorm over the k features of each column (eps 1e-5, biased variance, as PyTorch).
void layer_norm(const Eigen::VectorXf& gamma, const Eigen::VectorXf& beta, Rows& x, RowVec& scratch) {
  scratch = x.colwise().mean();
  x.rowwise() -= scratch;
  scratch = (x.square().colwise().mean() + 1e-5f).rsqrt();
  x.rowwise() *= scratch;
  for (Eigen::Index i = 0; i < x.rows(); ++i) x.row(i) = x.row(i) * gamma[i] + beta[i];
}

struct Workspace {
  Rows q, z, h, src, tgt, mem, a, f, logits;
  RowVec scratch, n, inv_sqrt_n, mean_x, mean_y, mean_t, dx, dy, dt;
};

}  // namespace

std::map<std::string, std::vector<std::int64_t>> expected_tensors(const ModelSpec& spec) {
  const std::int64_t k = spec.quantities;
  std::map<std::string, std::vector<std::int64_t>> m;
  add_linear(m, "eventconv.linear", k, k);
  add_linear(m, "classifier", 2, k);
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
  for (const auto& [key, value] : meta)
    if (key != "quantities" && key != "layers" && key != "L" && key != "T_us" && key != "N_max" && key != "threshold")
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
  for (const auto& [k, v] : spec.extra_metadata) file.metadata[k] = v;
  return from_tensors(file, "random model");
}

void GnnTransformer::save(const std::string& path) const { write_safetensors(path, tensors_); }

void GnnTransformer::score(const GraphBatch& batch, float* p_real, Trace* trace) const {
  if (batch.size == 0) return;
  thread_local Workspace w;
  const std::size_t n_events = batch.size;
  const auto cols = static_cast<Eigen::Index>((n_events + kLanePadding - 1) / kLanePadding * kLanePadding);
  const int k = spec_.quantities;
  const int n_max = batch.max_nodes;
  const auto column = [&](const std::vector<float>& f, int node) {
    RowVec v = RowVec::Zero(cols);
    v.head(static_cast<Eigen::Index>(n_events)) =
        Eigen::Map<const RowVec>(f.data() + static_cast<std::size_t>(node) * batch.capacity, static_cast<Eigen::Index>(n_events));
    return v;
  };
  // Node counts (padding columns count one node, so nothing divides by zero).
  w.n = RowVec::Ones(cols);
  for (std::size_t e = 0; e < n_events; ++e) w.n[static_cast<Eigen::Index>(e)] = batch.nodes[e];
  w.inv_sqrt_n = w.n.rsqrt();
  const RowVec x0 = column(batch.fx, 0), y0 = column(batch.fy, 0), t0 = column(batch.ft, 0);
  if (k == 6 || k == 7) {
    w.mean_x = RowVec::Zero(cols);
    w.mean_y = RowVec::Zero(cols);
    w.mean_t = RowVec::Zero(cols);
    for (int j = 0; j < n_max; ++j) {
      const RowVec mask = (w.n > static_cast<float>(j)).cast<float>();
      w.mean_x += mask * column(batch.fx, j);
      w.mean_y += mask * column(batch.fy, j);
      w.mean_t += mask * column(batch.ft, j);
    }
    w.mean_x /= w.n;
    w.mean_y /= w.n;
    w.mean_t /= w.n;
  }
  // EventConv: h = (1/N_max) sum over the graph's nodes of sigmoid(A q_j + a).
  w.h = Rows::Zero(k, cols);
  w.q.resize(k, cols);
  for (int j = 0; j < n_max; ++j) {
    const RowVec mask = (w.n > static_cast<float>(j)).cast<float>();
    if (j > 0 && (mask == 0.f).all()) break;
    w.dx = column(batch.fx, j) - x0;
    w.dy = column(batch.fy, j) - y0;
    w.dt = column(batch.ft, j) - t0;
    w.q.row(0) = w.dx;
    w.q.row(1) = w.dy;
    w.q.row(2) = w.dt;
    if (k == 4) w.q.row(3) = (w.dx.square() + w.dy.square() + w.dt.square()).sqrt();
    if (k >= 6) {
      w.q.row(3) = (x0 - w.mean_x).abs() * w.inv_sqrt_n;
      w.q.row(4) = (y0 - w.mean_y).abs() * w.inv_sqrt_n;
      w.q.row(5) = (t0 - w.mean_t).abs() * w.inv_sqrt_n;
    }
    if (k == 7) w.q.row(6) = (w.dx.square() + w.dy.square() + w.dt.square()).sqrt();
    affine(eventconv_.w, eventconv_.b, w.q, w.z);
    w.z = 1.f / (1.f + (-w.z).exp());
    for (int i = 0; i < k; ++i) w.h.row(i) += mask * w.z.row(i);
  }
  w.h /= static_cast<float>(spec_.N_max);
  if (trace) {
    trace->h.resize(n_events * static_cast<std::size_t>(k));
    for (std::size_t e = 0; e < n_events; ++e)
      for (int i = 0; i < k; ++i) trace->h[e * static_cast<std::size_t>(k) + static_cast<std::size_t>(i)] = w.h(i, static_cast<Eigen::Index>(e));
  }

  // The two sub-blocks of every nn.Transformer layer (norm_first = False):
  // x = norm(x + f(input)), and x = norm(x + linear2(relu(linear1(x)))).
  const auto add_and_norm = [&](const Affine& f, const Rows& input, const Norm& n, Rows& x) {
    affine(f.w, f.b, input, w.a);
    x += w.a;
    layer_norm(n.gamma, n.beta, x, w.scratch);
  };
  const auto feed_forward = [&](const Affine& ff1, const Affine& ff2, const Norm& n, Rows& x) {
    affine(ff1.w, ff1.b, x, w.f);
    w.f = w.f.max(0.f);
    add_and_norm(ff2, w.f, n, x);
  };
  const Rows* out = &w.h;
  if (spec_.layers > 0) {
    w.src = w.h;
    for (const auto& layer : encoder_) {
      add_and_norm(layer.attention, w.src, layer.norm1, w.src);
      feed_forward(layer.ff1, layer.ff2, layer.norm2, w.src);
    }
    layer_norm(encoder_norm_.gamma, encoder_norm_.beta, w.src, w.scratch);
    w.mem.swap(w.src);
    affine(target_.w, target_.b, w.h, w.tgt);
    for (const auto& layer : decoder_) {
      add_and_norm(layer.self_attention, w.tgt, layer.norm1, w.tgt);
      add_and_norm(layer.cross_attention, w.mem, layer.norm2, w.tgt);
      feed_forward(layer.ff1, layer.ff2, layer.norm3, w.tgt);
    }
    layer_norm(decoder_norm_.gamma, decoder_norm_.beta, w.tgt, w.scratch);
    out = &w.tgt;
  }
  affine(classifier_.w, classifier_.b, *out, w.logits);
  if (trace) {
    trace->logits.resize(2 * n_events);
    for (std::size_t e = 0; e < n_events; ++e)
      for (int i = 0; i < 2; ++i) trace->logits[2 * e + static_cast<std::size_t>(i)] = w.logits(i, static_cast<Eigen::Index>(e));
  }
  // softmax(logits)[1] = 1 / (1 + exp(l0 - l1))
  w.scratch = 1.f / (1.f + (w.logits.row(0) - w.logits.row(1)).exp());
  for (std::size_t e = 0; e < n_events; ++e) p_real[e] = w.scratch[static_cast<Eigen::Index>(e)];
}

}  // namespace evd
