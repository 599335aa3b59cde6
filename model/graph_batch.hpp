// The model's input: for a batch of events, the nodes of each event's local volume as features
// in [0.05, 0.95] relative to the volume (SYSTEM.md, The model), in structure-of-arrays form so
// that arithmetic runs across the batch. Node 0 is the event itself; nodes 1.. are its
// neighbours, latest first.
#pragma once

#include <cstdint>
#include <vector>

namespace evd {

// The feature maps (SYSTEM.md, The model), defined once: the graph builder tabulates them.
// An offset of d pixels in a volume of half-width L:
inline float offset_feature(int d, int L) { return static_cast<float>(0.05 + 0.9 * static_cast<double>(d + L) / (2.0 * L)); }
// An age in a volume of depth T, given age_scale(T):
inline double age_scale(std::int64_t T) { return 0.9 / static_cast<double>(T); }
inline float age_feature(std::int64_t age_us, std::int64_t T, double scale) { return static_cast<float>(0.05 + static_cast<double>(T - age_us) * scale); }

struct GraphBatch {
  // The model reads events in tiles of this many (one AVX-512 vector): storage is rounded up.
  static constexpr std::size_t kTile = 16;

  int max_nodes = 10;     // N_max
  std::size_t size = 0;   // events in the batch
  std::size_t capacity = 0;  // events it has room for, a multiple of kTile; the stride of a node row
  std::vector<std::uint8_t> nodes;  // per event: 1..max_nodes
  // Feature `f` of node `j` of event `e` at [j * capacity + e]; fp is the node's polarity (1 ON,
  // 0 OFF), read only by models that take polarity.
  std::vector<float> fx, fy, ft, fp;
  // Per event: the stream's noise rate (Hz/pixel, stages/noise_rate.hpp) when it came; read only
  // by noise-calibrated models.
  std::vector<float> noise_rate;
  // Per event and window d: its support count (stages/support_counts.hpp) at [d * capacity + e];
  // read only by models calibrated with count terms, empty for the others.
  std::size_t support_windows = 0;
  std::vector<std::uint8_t> support_counts;
  // Per event: the stream's event rate (Hz/pixel), and its pixel's activity and its busiest
  // neighbour's (stages/pixel_activity.hpp); read only by models that take them.
  std::vector<float> event_rate, activity_own, activity_around;

  void reset(int n_max, std::size_t cap, std::size_t windows = 0) {
    max_nodes = n_max;
    capacity = (cap + kTile - 1) / kTile * kTile;
    size = 0;
    nodes.assign(capacity, 0);
    fx.assign(capacity * static_cast<std::size_t>(n_max), 0.f);
    fy.assign(fx.size(), 0.f);
    ft.assign(fx.size(), 0.f);
    fp.assign(fx.size(), 0.f);
    noise_rate.assign(capacity, 0.f);
    event_rate.assign(capacity, 0.f);
    activity_own.assign(capacity, 0.f);
    activity_around.assign(capacity, 0.f);
    support_windows = windows;
    support_counts.assign(capacity * windows, 0);
  }
  // Node `node` of event `e`: a neighbour at (dx, dy) pixels from the event and `age_us` older
  // (0 for the event itself), of polarity `p`, in a volume of half-width L and depth T.
  void set_node(std::size_t e, int node, int dx, int dy, std::int64_t age_us, int L, std::int64_t T, std::uint8_t p = 0) {
    const std::size_t i = static_cast<std::size_t>(node) * capacity + e;
    fx[i] = offset_feature(dx, L);
    fy[i] = offset_feature(dy, L);
    ft[i] = age_feature(age_us, T, age_scale(T));
    fp[i] = static_cast<float>(p & 1);
  }
  float& x(int node, std::size_t e) { return fx[static_cast<std::size_t>(node) * capacity + e]; }
  float& y(int node, std::size_t e) { return fy[static_cast<std::size_t>(node) * capacity + e]; }
  float& t(int node, std::size_t e) { return ft[static_cast<std::size_t>(node) * capacity + e]; }
  float& p(int node, std::size_t e) { return fp[static_cast<std::size_t>(node) * capacity + e]; }
  float x(int node, std::size_t e) const { return fx[static_cast<std::size_t>(node) * capacity + e]; }
  float y(int node, std::size_t e) const { return fy[static_cast<std::size_t>(node) * capacity + e]; }
  float t(int node, std::size_t e) const { return ft[static_cast<std::size_t>(node) * capacity + e]; }
};

}  // namespace evd
