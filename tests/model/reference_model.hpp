// A plain scalar, double-precision implementation of SYSTEM.md "The model", written from the
// specification with the full attention formulation (softmax over the length-1 sequence), to
// check the fast Eigen forward pass against.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "model/safetensors.hpp"

namespace evd::test {

struct RawNode {
  int dx, dy;
  std::int64_t age_us;
};

class ReferenceModel {
 public:
  ReferenceModel(const TensorFile& f, int quantities, int layers, int L, std::int64_t T, int n_max)
      : f_(f), k_(quantities), width_(static_cast<int>(f.tensors.at("eventconv.linear.weight").shape[0])), layers_(layers), L_(L), T_(T), n_max_(n_max) {}

  // p(real) and the graph signature h of one graph (node 0 = the event itself).
  double p_real(const std::vector<RawNode>& nodes, std::vector<double>* h_out = nullptr, std::vector<double>* logits_out = nullptr) const {
    const std::size_t n = nodes.size();
    std::vector<double> fx(n), fy(n), ft(n);
    for (std::size_t j = 0; j < n; ++j) {
      fx[j] = 0.05 + 0.9 * (nodes[j].dx + L_) / (2.0 * L_);
      fy[j] = 0.05 + 0.9 * (nodes[j].dy + L_) / (2.0 * L_);
      ft[j] = 0.05 + 0.9 * static_cast<double>(T_ - nodes[j].age_us) / static_cast<double>(T_);
    }
    double mx = 0, my = 0, mt = 0;
    for (std::size_t j = 0; j < n; ++j) mx += fx[j], my += fy[j], mt += ft[j];
    mx /= static_cast<double>(n), my /= static_cast<double>(n), mt /= static_cast<double>(n);
    std::vector<double> h(static_cast<std::size_t>(width_), 0.0);
    for (std::size_t j = 0; j < n; ++j) {
      const double q1 = fx[j] - fx[0], q2 = fy[j] - fy[0], q3 = ft[j] - ft[0];
      const double s = std::sqrt(static_cast<double>(n));
      const double all[7] = {q1, q2, q3, std::fabs(fx[0] - mx) / s, std::fabs(fy[0] - my) / s, std::fabs(ft[0] - mt) / s,
                             std::sqrt(q1 * q1 + q2 * q2 + q3 * q3)};
      std::vector<double> q;
      if (k_ == 3) q = {all[0], all[1], all[2]};
      if (k_ == 4) q = {all[0], all[1], all[2], all[6]};
      if (k_ == 6) q = {all[0], all[1], all[2], all[3], all[4], all[5]};
      if (k_ == 7) q.assign(all, all + 7);
      const auto z = linear("eventconv.linear", q);
      for (int i = 0; i < width_; ++i) h[static_cast<std::size_t>(i)] += 1.0 / (1.0 + std::exp(-z[static_cast<std::size_t>(i)]));
    }
    for (auto& v : h) v /= n_max_;
    if (h_out) *h_out = h;
    std::vector<double> o = h;
    if (layers_ > 0) {
      std::vector<double> mem = h;
      for (int i = 0; i < layers_; ++i) {
        const std::string p = "transformer.encoder.layers." + std::to_string(i) + ".";
        mem = norm(p + "norm1", add(mem, attention(p + "self_attn", mem, mem)));
        mem = norm(p + "norm2", add(mem, feed_forward(p, mem)));
      }
      mem = norm("transformer.encoder.norm", mem);
      std::vector<double> y = linear("target", h);
      for (int i = 0; i < layers_; ++i) {
        const std::string p = "transformer.decoder.layers." + std::to_string(i) + ".";
        y = norm(p + "norm1", add(y, attention(p + "self_attn", y, y)));
        y = norm(p + "norm2", add(y, attention(p + "multihead_attn", y, mem)));
        y = norm(p + "norm3", add(y, feed_forward(p, y)));
      }
      o = norm("transformer.decoder.norm", y);
    }
    const auto logits = linear("classifier", o);
    if (logits_out) *logits_out = logits;
    const double m = std::max(logits[0], logits[1]);
    return std::exp(logits[1] - m) / (std::exp(logits[0] - m) + std::exp(logits[1] - m));
  }

 private:
  const Tensor& t(const std::string& name) const { return f_.tensors.at(name); }
  std::vector<double> affine(const Tensor& w, const Tensor& b, const std::vector<double>& x, std::size_t row0, std::size_t rows) const {
    const std::size_t in = static_cast<std::size_t>(w.shape[1]);
    std::vector<double> y(rows);
    for (std::size_t r = 0; r < rows; ++r) {
      double s = b.data[row0 + r];
      for (std::size_t c = 0; c < in; ++c) s += static_cast<double>(w.data[(row0 + r) * in + c]) * x[c];
      y[r] = s;
    }
    return y;
  }
  std::vector<double> linear(const std::string& name, const std::vector<double>& x) const {
    return affine(t(name + ".weight"), t(name + ".bias"), x, 0, static_cast<std::size_t>(t(name + ".weight").shape[0]));
  }
  // nn.MultiheadAttention with nhead = width (head size 1) over sequences of length 1.
  std::vector<double> attention(const std::string& name, const std::vector<double>& query, const std::vector<double>& kv) const {
    const auto k = static_cast<std::size_t>(width_);
    const Tensor& w = t(name + ".in_proj_weight");
    const Tensor& b = t(name + ".in_proj_bias");
    const auto qp = affine(w, b, query, 0, k), kp = affine(w, b, kv, k, k), vp = affine(w, b, kv, 2 * k, k);
    std::vector<double> heads(k);
    for (std::size_t i = 0; i < k; ++i) {
      const double score = qp[i] * kp[i];  // scaled by 1/sqrt(head size 1)
      const double weight = std::exp(score - score);  // softmax over one key
      heads[i] = weight * vp[i];
    }
    return linear(name + ".out_proj", heads);
  }
  std::vector<double> feed_forward(const std::string& p, const std::vector<double>& x) const {
    auto a = linear(p + "linear1", x);
    for (auto& v : a) v = v > 0 ? v : 0;
    return linear(p + "linear2", a);
  }
  std::vector<double> norm(const std::string& name, const std::vector<double>& x) const {
    double mean = 0, var = 0;
    for (double v : x) mean += v;
    mean /= static_cast<double>(x.size());
    for (double v : x) var += (v - mean) * (v - mean);
    var /= static_cast<double>(x.size());
    std::vector<double> y(x.size());
    for (std::size_t i = 0; i < x.size(); ++i)
      y[i] = (x[i] - mean) / std::sqrt(var + 1e-5) * t(name + ".weight").data[i] + t(name + ".bias").data[i];
    return y;
  }
  static std::vector<double> add(std::vector<double> a, const std::vector<double>& b) {
    for (std::size_t i = 0; i < a.size(); ++i) a[i] += b[i];
    return a;
  }

  TensorFile f_;
  int k_, width_, layers_, L_;  // k_: quantities; width_: of h and the transformer
  std::int64_t T_;
  int n_max_;
};

}  // namespace evd::test
