// The graph-sample file that `evdenoise dataset build` writes and the trainer and evaluator read:
// for each sampled event, its local-volume graph as the model takes it (node features in
// [0.05, 0.95], node 0 the event itself, then its neighbours latest first), its label, its split
// (0 train, 1 test) and where it came from. One HDF5 file:
//
//   /samples/x, /samples/y, /samples/t   float32 [n, N_max]  node features (unused nodes 0)
//   /samples/p                           uint8   [n, N_max]  node polarity, 1 ON (absent in older files)
//   /samples/nodes                       uint8   [n]         nodes in the graph, 1..N_max
//   /samples/label                       uint8   [n]         1 real, 0 noise
//   /samples/split                       uint8   [n]         0 train, 1 test
//   /samples/scene                       uint16  [n]         index into the scene list
//   /samples/event_index                 uint64  [n]         the event's position in its scene file
//   /samples/noise_rate                  float32 [n]         the stream's noise rate then, Hz/pixel
//                                                            (stages/noise_rate.hpp; absent in older files)
//   /samples/support_counts              uint8   [n, D]      the event's support counts, D windows
//                                                            (stages/support_counts.hpp; absent in older files)
//   /samples/support_windows_us          int64   [D]         those windows
//   /samples/event_rate                  float32 [n]         the stream's rate of all events then,
//                                                            over the noise rate's window (absent in older files)
//   /samples/activity                    float32 [n, 2]      the event's pixel activity and its
//                                                            busiest neighbour's (stages/pixel_activity.hpp;
//                                                            absent in older files)
//   attributes of /samples: L, T_us, N_max (int64), scenes (JSON text: [{"path", "tag"}, ...]),
//   with noise_rate: noise_support_us, noise_window_us (int64), how it was measured; with
//   support_counts: support_radius (int64); with activity: activity_bin_us and
//   activity_floor_us (int64; absent in older files: 0, raw counts)
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace evd {

struct GraphSamples {
  int L = 2;
  std::int64_t T_us = 50'000;
  int N_max = 10;
  std::vector<float> x, y, t;  // sample i, node j at [i * N_max + j]
  std::vector<std::uint8_t> p; // likewise; empty when the file has no polarity
  std::vector<std::uint8_t> nodes, label, split;
  std::vector<std::uint16_t> scene;
  std::vector<std::uint64_t> event_index;
  std::vector<float> noise_rate;  // per sample; empty when the file has none
  std::int64_t noise_support_us = 0, noise_window_us = 0;  // how noise_rate was measured
  std::vector<std::uint8_t> support_counts;  // sample i, window d at [i * support_windows_us.size() + d]; may be empty
  int support_radius = 0;                    // how they were counted
  std::vector<std::int64_t> support_windows_us;
  std::vector<float> event_rate;  // per sample; empty when the file has none
  std::vector<float> activity;    // sample i: own at [2 i], around at [2 i + 1]; may be empty
  std::int64_t activity_bin_us = 0;
  std::int64_t activity_floor_us = 0;  // stages/pixel_activity.hpp: 0 raw counts, else scaled
  struct Scene {
    std::string path, tag;
  };
  std::vector<Scene> scenes;

  std::size_t size() const { return nodes.size(); }
};

// One weight per sample of split `split` (0 train, 1 test), in sample order, such that every scene
// tag has the same total and the mean is 1: each light level or noise rate counts the same,
// however many scenes and samples carry it. A tag that `emphasis` names has its factor times the
// others' total instead (the mean stays 1). Throws std::invalid_argument for an emphasised tag that
// no sample of the split carries or a factor that is not positive and finite.
std::vector<double> tag_balanced_weights(const GraphSamples& samples, int split, const std::map<std::string, double>& emphasis = {});

// Both throw FormatError naming the file and the dataset or attribute that is wrong.
void write_graph_samples(const std::string& path, const GraphSamples& samples);
GraphSamples read_graph_samples(const std::string& path);

}  // namespace evd
