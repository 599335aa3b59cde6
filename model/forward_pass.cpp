// The forward pass, compiled once per instruction set: EVD_FORWARD_NS names this copy's namespace
// (forward_baseline, forward_avx2, forward_avx512) and the build renames Eigen's to match, so that
// nothing compiled here is shared with another copy or the rest of the program.
//
// It runs on tiles of GraphBatch::kTile events: one fixed-size Eigen array per feature, so a whole
// tile's activations stay in vector registers from the node features to the logits, and every lane
// runs the same instructions (no scalar tail): an event's score does not depend on its neighbours
// in the batch. The number of quantities is a template parameter so that the small matrix
// products unroll completely.
#include <Eigen/Core>
#include <algorithm>
#include <cstring>

#include "model/forward_pass.hpp"
#include "model/stream_inputs.hpp"

#ifndef EVD_FORWARD_NS
#error "forward_pass.cpp is compiled once per instruction set, with EVD_FORWARD_NS naming it"
#endif

namespace evd::forward::EVD_FORWARD_NS {
namespace {

using Lane = Eigen::Array<float, GraphBatch::kTile, 1>;
template <int K>
using Tile = std::array<Lane, K>;

template <int In, int Out>
EIGEN_STRONG_INLINE void affine(const Affine& f, const Tile<In>& x, Tile<Out>& y) {
  const float* w = f.w.data();
  for (int i = 0; i < Out; ++i) {
    Lane acc = Lane::Constant(f.b.data()[i]);
    for (int j = 0; j < In; ++j) acc += w[j * Out + i] * x[static_cast<std::size_t>(j)];
    y[static_cast<std::size_t>(i)] = acc;
  }
}

// LayerNorm over the K features of each event (eps 1e-5, biased variance, as PyTorch).
template <int K>
EIGEN_STRONG_INLINE void layer_norm(const Norm& nm, Tile<K>& x) {
  constexpr float inv_k = 1.f / static_cast<float>(K);  // a multiply: divisions are slow
  const float* gamma = nm.gamma.data();
  const float* beta = nm.beta.data();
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

EIGEN_STRONG_INLINE Lane load_lane(const float* at) { return Lane(Eigen::Map<const Lane>(at)); }

// y = relu(W x + b) for 16 events at a time; H outputs, or any number with H = 0.
template <int H>
EIGEN_STRONG_INLINE void dense_relu_tiles(const Affine& f, const Lane* x, Lane* y) {
  const float* w = f.w.data();
  const float* b = f.b.data();
  if constexpr (H > 0) {
    // A fixed width: the H sums in vector registers for the whole pass over the inputs (an array
    // of Eigen lanes stays in memory, and each multiply-add then waits on a store).
    using V = float __attribute__((vector_size(4 * GraphBatch::kTile)));
    static_assert(sizeof(V) == sizeof(Lane));
    V acc[H];
#pragma GCC unroll 64
    for (int i = 0; i < H; ++i) acc[i] = V{} + b[i];
    for (int j = 0; j < f.cols; ++j) {
      const float* column = w + j * H;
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
    for (int i = 0; i < f.rows; ++i) y[i] = Lane::Constant(b[i]);
    for (int j = 0; j < f.cols; ++j) {
      const float* column = w + j * f.rows;
      for (int i = 0; i < f.rows; ++i) y[i] += column[i] * x[j];
    }
    for (int i = 0; i < f.rows; ++i) y[i] = y[i].max(0.f);
  }
}

// The stream inputs' contribution to the logits of one tile: their features through two ReLU
// layers, into the classifier's columns after the transformer's. stream_features() computed with
// fewer logarithms, the same numbers up to rounding (the parity tests hold it to libtorch's): a
// count's ln(1 + c) and ln(c + 0.5) come from tables, so that only ln(lambda + 0.5) is left per
// window. Fixed arrays on the stack: this runs once per 16 events, where an allocation would cost
// more than the arithmetic.
// With `m.stream_graph`, the graph's output `out` follows the features into the first layer.
template <int E>
EIGEN_STRONG_INLINE void add_stream_inputs(const Weights& m, const GraphBatch& batch, std::size_t first, const Tile<E>& out, Tile<2>& logits) {
  using Counts = Eigen::Array<std::uint8_t, GraphBatch::kTile, 1>;
  constexpr auto kMaxFeatures = static_cast<std::size_t>(StreamInputSpec::kMaxFeatures + E);
  constexpr auto kMaxHidden = static_cast<std::size_t>(StreamInputSpec::kMaxHidden);
  const auto lane = [&](const std::vector<float>& v) -> Lane { return load_lane(v.data() + first).max(0.f); };
  const std::size_t D = m.stream_windows;
  std::array<Lane, kMaxFeatures> x;
  const Lane rate = lane(batch.noise_rate);
  x[0] = (rate + 0.1f).log();
  x[1] = (lane(batch.event_rate) + 0.1f).log();
  for (std::size_t d = 0; d < D; ++d) {
    const Counts c = Eigen::Map<const Counts>(batch.support_counts.data() + d * batch.capacity + first);
    for (Eigen::Index e = 0; e < static_cast<Eigen::Index>(GraphBatch::kTile); ++e) {
      x[2 + d][e] = m.log_count_plus_one[c[e]];
      x[2 + D + d][e] = m.log_count_plus_half[c[e]];
    }
    x[2 + D + d] -= (rate * m.chance_per_rate.data()[d] + 0.5f).log();
  }
  x[2 + 2 * D] = (lane(batch.activity_own) + 1.f).log();
  x[3 + 2 * D] = x[2 + 2 * D] - (lane(batch.activity_around) + 1.f).log();
  if (m.stream_graph) std::copy(out.begin(), out.end(), x.begin() + static_cast<std::ptrdiff_t>(4 + 2 * D));
  std::array<Lane, kMaxHidden> first_layer, second_layer;
  // Input by input across all outputs (each column of the column-major weights read in order),
  // at a width known at compile time where it can be.
  const auto layer = [&](const Affine& f, const Lane* input, Lane* y) {
    switch (f.rows) {
      case 8: return dense_relu_tiles<8>(f, input, y);
      case 16: return dense_relu_tiles<16>(f, input, y);
      case 32: return dense_relu_tiles<32>(f, input, y);
      default: return dense_relu_tiles<0>(f, input, y);
    }
  };
  layer(m.stream1, x.data(), first_layer.data());
  layer(m.stream2, first_layer.data(), second_layer.data());
  const int hidden = m.stream2.rows, width = m.classifier.cols - hidden;
  const float* w = m.classifier.w.data();  // 2 rows
  for (int k = 0; k < 2; ++k)
    for (int h = 0; h < hidden; ++h) logits[static_cast<std::size_t>(k)] += w[(width + h) * 2 + k] * second_layer[static_cast<std::size_t>(h)];
}

template <int Q, bool P, int E>
// flatten: GCC leaves the layer helpers out of line otherwise, and their calls cost a third.
__attribute__((flatten)) void score_tiles(const Weights& m, const GraphBatch& batch, float* p_real, TraceOut trace, bool as_logit) {
  constexpr int K = Q + (P ? 1 : 0);  // quantities per node; E: the width of h and the transformer
  const std::size_t stride = batch.capacity;
  const int n_max = batch.max_nodes;
  const auto load = [&](const std::vector<float>& f, int node, std::size_t first) {
    return load_lane(f.data() + static_cast<std::size_t>(node) * stride + first);
  };
  for (std::size_t first = 0; first < batch.size; first += GraphBatch::kTile) {
    // Node counts; padding lanes count one node, so that nothing divides by zero.
    Lane n;
    for (std::size_t e = 0; e < GraphBatch::kTile; ++e) n[static_cast<Eigen::Index>(e)] = std::max<float>(1.f, batch.nodes.data()[first + e]);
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
      affine<K, E>(m.eventconv, q, z);
      for (int i = 0; i < E; ++i) h[static_cast<std::size_t>(i)] += mask * sigmoid(z[static_cast<std::size_t>(i)]);
    }
    const float inv_n_max = 1.f / static_cast<float>(m.n_max);
    for (auto& v : h) v *= inv_n_max;
    // Not std::min, which would take kTile by reference and so emit it here, shared with other objects.
    const std::size_t left = batch.size - first, valid = left < GraphBatch::kTile ? left : GraphBatch::kTile;
    if (trace.h)
      for (std::size_t e = 0; e < valid; ++e)
        for (int i = 0; i < E; ++i) trace.h[(first + e) * E + static_cast<std::size_t>(i)] = h[static_cast<std::size_t>(i)][static_cast<Eigen::Index>(e)];

    // The two sub-blocks of every nn.Transformer layer (norm_first = False):
    // x = norm(x + f(input)), and x = norm(x + linear2(relu(linear1(x)))).
    Tile<E> a;
    const auto add_and_norm = [&](const Affine& f, const Tile<E>& input, const Norm& nm, Tile<E>& x) {
      affine<E, E>(f, input, a);
      for (int i = 0; i < E; ++i) x[static_cast<std::size_t>(i)] += a[static_cast<std::size_t>(i)];
      layer_norm<E>(nm, x);
    };
    const auto feed_forward = [&](const Affine& ff1, const Affine& ff2, const Norm& nm, Tile<E>& x) {
      Tile<2 * E> wide;
      affine<E, 2 * E>(ff1, x, wide);
      for (auto& v : wide) v = v.max(0.f);
      affine<2 * E, E>(ff2, wide, a);
      for (int i = 0; i < E; ++i) x[static_cast<std::size_t>(i)] += a[static_cast<std::size_t>(i)];
      layer_norm<E>(nm, x);
    };
    Tile<E> out = h;
    const std::size_t layers = m.encoder.size();
    if (layers > 0) {
      Tile<E> memory = h;
      for (std::size_t l = 0; l < layers; ++l) {
        const EncoderLayer& layer = m.encoder.data()[l];
        add_and_norm(layer.attention, memory, layer.norm1, memory);
        feed_forward(layer.ff1, layer.ff2, layer.norm2, memory);
      }
      layer_norm<E>(m.encoder_norm, memory);
      affine<E, E>(m.target, h, out);
      for (std::size_t l = 0; l < layers; ++l) {
        const DecoderLayer& layer = m.decoder.data()[l];
        add_and_norm(layer.self_attention, out, layer.norm1, out);
        add_and_norm(layer.cross_attention, memory, layer.norm2, out);
        feed_forward(layer.ff1, layer.ff2, layer.norm3, out);
      }
      layer_norm<E>(m.decoder_norm, out);
    }
    Tile<2> logits;
    affine<E, 2>(m.classifier, out, logits);
    if (m.stream_inputs) add_stream_inputs<E>(m, batch, first, out, logits);
    if (trace.logits)
      for (std::size_t e = 0; e < valid; ++e)
        for (std::size_t i = 0; i < 2; ++i) trace.logits[2 * (first + e) + i] = logits[i][static_cast<Eigen::Index>(e)];
    // softmax(logits)[1] = 1 / (1 + exp(l0 - l1))
    Lane minus_z = logits[0] - logits[1];
    if (m.calibrated) {
      const auto& w = m.calibration_w;
      const Lane l = -minus_z;
      const Lane u = (load_lane(batch.noise_rate.data() + first).max(0.f) + m.rate_offset_hz).log();
      minus_z = -(w[0] * l + w[1] * u + w[2] * l * u + w[3]);
      // The count terms: a table lookup per event and window, a gather that lanes cannot share.
      const std::size_t row = m.support_row;
      for (std::size_t d = 0; d < m.calibration_windows; ++d) {
        const std::uint8_t* counts = batch.support_counts.data() + d * batch.capacity + first;
        const float* table = m.support_table.data() + d * row;
        for (std::size_t e = 0; e < GraphBatch::kTile; ++e) {
          const auto i = static_cast<Eigen::Index>(e);
          const float* entry = table + 2 * std::min<std::size_t>(counts[e], row / 2 - 1);
          minus_z[i] -= entry[0] + entry[1] * u[i];
        }
      }
    }
    const Lane p = as_logit ? Lane(-minus_z) : Lane(1.f / (1.f + minus_z.exp()));
    for (std::size_t e = 0; e < valid; ++e) p_real[first + e] = p[static_cast<Eigen::Index>(e)];
  }
}

template <int E>
void score_with_width(const Weights& m, const GraphBatch& batch, float* p_real, TraceOut trace, bool as_logit) {
  // E = 0: the paper's width, k, which depends on the subset.
  switch (m.quantities * 2 + (m.polarity ? 1 : 0)) {
    case 6: return score_tiles<3, false, E ? E : 3>(m, batch, p_real, trace, as_logit);
    case 7: return score_tiles<3, true, E ? E : 4>(m, batch, p_real, trace, as_logit);
    case 8: return score_tiles<4, false, E ? E : 4>(m, batch, p_real, trace, as_logit);
    case 9: return score_tiles<4, true, E ? E : 5>(m, batch, p_real, trace, as_logit);
    case 12: return score_tiles<6, false, E ? E : 6>(m, batch, p_real, trace, as_logit);
    case 13: return score_tiles<6, true, E ? E : 7>(m, batch, p_real, trace, as_logit);
    case 14: return score_tiles<7, false, E ? E : 7>(m, batch, p_real, trace, as_logit);
    default: return score_tiles<7, true, E ? E : 8>(m, batch, p_real, trace, as_logit);
  }
}

}  // namespace

void score(const Weights& m, const GraphBatch& batch, float* p_real, TraceOut trace, bool as_logit) {
  switch (m.width) {  // the paper's widths are 3..8
    case 16: return score_with_width<16>(m, batch, p_real, trace, as_logit);
    case 32: return score_with_width<32>(m, batch, p_real, trace, as_logit);
    default: return score_with_width<0>(m, batch, p_real, trace, as_logit);
  }
}

}  // namespace evd::forward::EVD_FORWARD_NS
