#include "model/operating_point.hpp"

#include "model/metadata.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace evd {

namespace {

std::uint64_t parse_positive(const std::map<std::string, std::string>& meta, const std::string& key) {
  return static_cast<std::uint64_t>(metadata_integer(meta, key, "the model has an adaptive operating point", 1, std::int64_t{1} << 40));
}

// Digits enough that the value reads back the same.
std::string exact_text(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

}  // namespace

const std::vector<std::string>& OperatingPointParams::metadata_keys() {
  static const std::vector<std::string> keys{"operating_point", "probe_every", "probe_horizon_us", "probe_min", "probe_update_every",
                                               "probe_shift_cost", "probe_shift_cost_by_noise", "probe_shift_cost_noise_power", "probe_max_shift",
                                               "hot_memory_min_removed", "hot_memory_bin_us", "hot_memory_min_share"};
  return keys;
}

void OperatingPointParams::to_metadata(std::map<std::string, std::string>& meta) const {
  meta["operating_point"] = "adaptive";
  meta["probe_every"] = std::to_string(probe_every);
  meta["probe_horizon_us"] = std::to_string(horizon_us);
  meta["probe_min"] = std::to_string(min_probes);
  meta["probe_update_every"] = std::to_string(update_every);
  if (shift_cost != 0) meta["probe_shift_cost"] = exact_text(shift_cost);
  if (shift_cost_by_noise) meta["probe_shift_cost_by_noise"] = "1";
  if (shift_cost_by_noise && noise_power != 1) meta["probe_shift_cost_noise_power"] = exact_text(noise_power);
  if (max_shift < kNoShiftLimit) meta["probe_max_shift"] = exact_text(max_shift);
  if (hot_memory.on()) {
    meta["hot_memory_min_removed"] = std::to_string(hot_memory.min_removed);
    meta["hot_memory_bin_us"] = std::to_string(hot_memory.bin_us);
    meta["hot_memory_min_share"] = exact_text(hot_memory.min_share);
  }
}

std::optional<OperatingPointParams> OperatingPointParams::from_metadata(const std::map<std::string, std::string>& meta) {
  const auto it = meta.find("operating_point");
  if (it == meta.end() || it->second == "fixed") return std::nullopt;
  if (it->second != "adaptive") throw std::invalid_argument("metadata 'operating_point' = '" + it->second + "' is not 'fixed' or 'adaptive'");
  OperatingPointParams p;
  p.probe_every = static_cast<std::uint32_t>(std::min<std::uint64_t>(parse_positive(meta, "probe_every"), 1u << 20));
  p.horizon_us = static_cast<std::int64_t>(parse_positive(meta, "probe_horizon_us"));
  p.min_probes = static_cast<std::uint32_t>(std::min<std::uint64_t>(parse_positive(meta, "probe_min"), 1u << 30));
  p.update_every = static_cast<std::uint32_t>(std::min<std::uint64_t>(parse_positive(meta, "probe_update_every"), 1u << 30));
  p.shift_cost = metadata_real(meta, "probe_shift_cost", 0.0, 0.0, 1.0);
  if (const double by_noise = metadata_real(meta, "probe_shift_cost_by_noise", 0.0, 0.0, 1.0); by_noise == 1.0) p.shift_cost_by_noise = true;
  else if (by_noise != 0.0) throw std::invalid_argument("metadata 'probe_shift_cost_by_noise' must be 0 or 1");
  p.noise_power = metadata_real(meta, "probe_shift_cost_noise_power", 1.0, 0.0, 64.0);
  p.max_shift = static_cast<float>(metadata_real(meta, "probe_max_shift", kNoShiftLimit, 0.0, kNoShiftLimit));
  if (meta.count("hot_memory_min_removed")) {
    const char* what = "the model has a hot-pixel memory";
    p.hot_memory.min_removed = static_cast<std::uint32_t>(metadata_integer(meta, "hot_memory_min_removed", what, 1, 65535));
    p.hot_memory.bin_us = metadata_integer(meta, "hot_memory_bin_us", what, 1, std::int64_t{1} << 40);
    p.hot_memory.min_share = metadata_real(meta, "hot_memory_min_share", 0.0, 0.0, 1.0);
  }
  return p;
}

}  // namespace evd
