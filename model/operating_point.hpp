// How a model's decisions are made from its scores: at the model's fixed threshold, or at an
// operating point every stream sets for itself (stages/adaptive_threshold.hpp), with the settings
// a model file carries for it.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace evd {

struct OperatingPointParams {
  std::uint32_t probe_every = 16;      // a probe before every this many valid events
  std::int64_t horizon_us = 1'000'000; // the histograms' memory: weights fall by e per horizon
  std::uint32_t min_probes = 256;      // probes before the cut adapts
  std::uint32_t update_every = 256;    // events between two recomputations of the cut
  bool operator==(const OperatingPointParams&) const = default;

  // Model metadata: "operating_point" = "adaptive", "probe_every", "probe_horizon_us",
  // "probe_min", "probe_update_every".
  void to_metadata(std::map<std::string, std::string>& meta) const;
  // std::nullopt when the model has a fixed threshold ("operating_point" absent or "fixed");
  // throws std::invalid_argument on bad values.
  static std::optional<OperatingPointParams> from_metadata(const std::map<std::string, std::string>& meta);
  static const std::vector<std::string>& metadata_keys();
};

}  // namespace evd
