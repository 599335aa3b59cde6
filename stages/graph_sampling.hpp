// Balanced graph samples from a labelled stream, the paper's way: per scene, as many real as
// noise events (the paper: 4000 + 4000), chosen by seed, each with its local-volume graph built
// on the whole stream, and split train/test.
#pragma once

#include <cstdint>
#include <vector>

#include "io/graph_dataset.hpp"
#include <evdenoise/reader.hpp>
#include "model/gnn_transformer.hpp"
#include "stages/neighbourhood_index.hpp"

namespace evd {

// Indices (ascending) of `per_class` real and `per_class` noise events from index `first` on, or
// of as many as the smaller class has of each there: the same seed, the same choice.
std::vector<std::uint64_t> choose_balanced(const std::vector<std::uint8_t>& labels, std::size_t per_class, std::uint64_t seed,
                                           std::uint64_t first = 0);
// The same, with `share` of the noise events (as far as there are) drawn from those `marked`
// (1 per event: e.g. a hot pixel's), the rest from the others: rare kinds of noise get enough
// samples to be learned. share 0 is choose_balanced.
std::vector<std::uint64_t> choose_balanced(const std::vector<std::uint8_t>& labels, std::size_t per_class, std::uint64_t seed,
                                           const std::vector<std::uint8_t>& marked, double share);

// Streams `reader` (a labelled stream, from its start) and appends the graphs of the `chosen`
// events to `out` with their labels, scene number and split: a seeded `train_fraction` of the
// chosen events of each class is train (0), the rest test (1). Each sample also gets the
// stream's noise rate and event rate when its event came (stages/noise_rate.hpp, measured by
// `rate`), its pixel activity (stages/pixel_activity.hpp, bins of `activity_bin_us`, scaled with
// `activity_floor_us`) and, when
// `support` has windows, its support counts (stages/support_counts.hpp).
void append_graph_samples(EventReader& reader, const std::vector<std::uint64_t>& chosen, const Window& window, std::uint16_t scene,
                          double train_fraction, std::uint64_t seed, GraphSamples& out, const NoiseRateParams& rate = {},
                          const SupportCountParams& support = {}, std::int64_t activity_bin_us = std::int64_t{1} << 17,
                          std::int64_t activity_floor_us = 0);

// p(real) of `model` for every sample (its graphs, noise rates and support counts, as they are
// stored), in sample order. Throws std::invalid_argument when the samples' window is not the
// model's, or a noise-calibrated model meets samples whose rate or counts are missing or measured
// otherwise.
// With `logit_diff`, also the network's logit1 - logit0 per sample, before any calibration.
std::vector<float> score_graph_samples(const GnnTransformer& model, const GraphSamples& samples, std::vector<float>* logit_diff = nullptr);

}  // namespace evd
