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

// After the cut: a pixel that had at least `min_removed` of its events removed by the model over
// its current and previous bin of `bin_us`, and at least `min_share` of them, is held to be hot,
// and its events are removed (stages/hot_pixel_memory.hpp). min_removed 0: off.
struct HotPixelMemoryParams {
  std::uint32_t min_removed = 0;
  std::int64_t bin_us = std::int64_t{1} << 19;
  double min_share = 0;
  bool on() const { return min_removed > 0; }
  bool operator==(const HotPixelMemoryParams&) const = default;
};

struct OperatingPointParams {
  std::uint32_t probe_every = 16;      // a probe before every this many valid events
  std::int64_t horizon_us = 1'000'000; // the histograms' memory: weights fall by e per horizon
  std::uint32_t min_probes = 256;      // probes before the cut adapts
  std::uint32_t update_every = 256;    // events between two recomputations of the cut
  // What a move away from the model's own threshold must pay, in the balanced-accuracy gain's
  // units (shares of all events) per unit of logit, and how far it may go at most. The gain
  // scales with the share of signal, so on a stream that is nearly all noise, where the measured
  // gain is flat and its maximum left to chance, the cut stays near the model's threshold.
  static constexpr float kNoShiftLimit = 32.f;  // the whole logit range: no bound
  double shift_cost = 0;
  float max_shift = kNoShiftLimit;
  // The cost times the stream's share of noise as the histograms give it (the share of the
  // events below the probes' median over the probes' half): full on a stream of noise, where it
  // is needed, and a fraction of it where most events are signal and the gain is steep.
  bool shift_cost_by_noise = false;
  // With shift_cost_by_noise: the share raised to this power first (1: the share itself), so that
  // a power above 1 keeps the full cost on a stream of noise and lets a stream with some signal,
  // whose share the histograms may overstate on a sensor the network never saw, move more freely.
  double noise_power = 1;
  HotPixelMemoryParams hot_memory{};
  bool operator==(const OperatingPointParams&) const = default;

  // Model metadata: "operating_point" = "adaptive", "probe_every", "probe_horizon_us",
  // "probe_min", "probe_update_every", "probe_shift_cost", "probe_shift_cost_by_noise" and "probe_max_shift"
  // (optional),
  // and with a hot-pixel memory "hot_memory_min_removed", "hot_memory_bin_us" and
  // "hot_memory_min_share" (absent: none).
  void to_metadata(std::map<std::string, std::string>& meta) const;
  // std::nullopt when the model has a fixed threshold ("operating_point" absent or "fixed");
  // throws std::invalid_argument on bad values.
  static std::optional<OperatingPointParams> from_metadata(const std::map<std::string, std::string>& meta);
  static const std::vector<std::string>& metadata_keys();
};

}  // namespace evd
