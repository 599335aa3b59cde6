// Beyond the paper: what a model reads beside its graph, as inputs the network is trained with
// (the stream context): the stream's noise rate and event rate, the event's support counts over
// a wider square than its graph at several timescales, and its pixel's activity against its
// neighbours'. Each becomes features on a scale that carries across sensors and densities:
//
//   u = ln(r + 0.1), v = ln(rho + 0.1)            noise rate r and event rate rho, Hz/pixel
//   a_d = ln(1 + c_d)                            support count c_d in window d
//   s_d = ln((c_d + 0.5) / (lambda_d + 0.5))     against the count chance alone would give:
//         lambda_d = r / 2 x (pixels of the square) x window_d (same polarity, half the noise)
//   h = ln(1 + own), g = ln(1 + own) - ln(1 + around)   a hot pixel fires far more than its busiest neighbour
//
// 4 + 2 D features for D windows. This template is their definition, which the libtorch twin
// computes (a batch at a time); the Eigen model computes the same numbers with tables for the
// counts' logarithms (model/gnn_transformer.cpp), held to it by the Eigen = libtorch parity tests.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "model/measure_spec.hpp"

namespace evd {

struct StreamInputSpec {
  static constexpr int kMaxFeatures = 4 + 2 * static_cast<int>(SupportCountParams::kMaxWindows);
  static constexpr int kMaxHidden = 64;
  int hidden = 16;       // units of each of the two layers the features go through, 1..kMaxHidden
  MeasureSpec measures;  // noise and event rate, support counts, pixel activity: how they are taken
  // The graph's output (h in Case I, the transformer's otherwise) also enters the first layer,
  // after the features, so that the two meet in a nonlinear layer and not only at the linear
  // classifier (metadata "stream_inputs_graph" = "1"; absent: the features alone).
  bool graph = false;
  int features() const { return 4 + 2 * static_cast<int>(measures.support.windows()); }
  int first_layer_inputs(int graph_width) const { return features() + (graph ? graph_width : 0); }
  bool operator==(const StreamInputSpec&) const = default;

  // The standard one: the noise rate's settings, the 9x9 counts over nine windows, 131 ms bins.
  static StreamInputSpec standard();
  // Metadata: "stream_inputs_hidden", "stream_noise_support_us", "stream_noise_window_us",
  // "stream_support_radius", "stream_support_windows_us", "stream_activity_bin_us" and, for scaled
  // pixel activity, "stream_activity_floor_us" (absent: raw counts), and "stream_inputs_graph".
  void to_metadata(std::map<std::string, std::string>& meta) const;
  static std::optional<StreamInputSpec> from_metadata(const std::map<std::string, std::string>& meta);  // throws std::invalid_argument
  static const std::vector<std::string>& metadata_keys();
};

// The features above for arrays A of events (Eigen arrays or torch tensors: anything with
// elementwise +, -, *, / by arrays and floats, and .log()): `counts` holds one array per window,
// `out` receives features() of them, in the order above.
template <class A>
void stream_features(const StreamInputSpec& spec, const A& noise_rate, const A& event_rate, const A* counts, const A& own, const A& around, A* out) {
  const auto& windows = spec.measures.support.windows_us;
  const std::size_t D = windows.size();
  out[0] = (noise_rate + 0.1f).log();
  out[1] = (event_rate + 0.1f).log();
  const float half_square = 0.5f * static_cast<float>(spec.measures.support.max_count());
  for (std::size_t d = 0; d < D; ++d) out[2 + d] = (counts[d] + 1.f).log();
  for (std::size_t d = 0; d < D; ++d) {
    const A chance = noise_rate * (half_square * static_cast<float>(windows[d]) * 1e-6f);
    out[2 + D + d] = ((counts[d] + 0.5f) / (chance + 0.5f)).log();
  }
  const A own_log = (own + 1.f).log();
  out[2 + 2 * D] = own_log;
  out[3 + 2 * D] = own_log - (around + 1.f).log();
}

}  // namespace evd
