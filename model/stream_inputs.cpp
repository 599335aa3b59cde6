#include "model/stream_inputs.hpp"

#include "model/metadata.hpp"

#include <sstream>
#include <stdexcept>

namespace evd {

namespace {

std::int64_t integer(const std::map<std::string, std::string>& meta, const std::string& key) {
  return metadata_integer(meta, key, "the model takes stream inputs");
}

}  // namespace

StreamInputSpec StreamInputSpec::standard() {
  StreamInputSpec s;
  s.measures.noise_rate = s.measures.event_rate = true;
  s.measures.support = SupportCountParams::standard();
  s.measures.activity_bin_us = std::int64_t{1} << 17;
  return s;
}

const std::vector<std::string>& StreamInputSpec::metadata_keys() {
  static const std::vector<std::string> keys{"stream_inputs_hidden", "stream_noise_support_us", "stream_noise_window_us",
                                             "stream_support_radius", "stream_support_windows_us", "stream_activity_bin_us",
                                             "stream_activity_floor_us", "stream_inputs_graph"};
  return keys;
}

void StreamInputSpec::to_metadata(std::map<std::string, std::string>& meta) const {
  meta["stream_inputs_hidden"] = std::to_string(hidden);
  meta["stream_noise_support_us"] = std::to_string(measures.rate.support_us);
  meta["stream_noise_window_us"] = std::to_string(measures.rate.window_us);
  meta["stream_support_radius"] = std::to_string(measures.support.radius);
  std::string windows;
  for (const auto w : measures.support.windows_us) windows += (windows.empty() ? "" : " ") + std::to_string(w);
  meta["stream_support_windows_us"] = windows;
  meta["stream_activity_bin_us"] = std::to_string(measures.activity_bin_us);
  if (measures.activity_floor_us > 0) meta["stream_activity_floor_us"] = std::to_string(measures.activity_floor_us);
  if (graph) meta["stream_inputs_graph"] = "1";
}

std::optional<StreamInputSpec> StreamInputSpec::from_metadata(const std::map<std::string, std::string>& meta) {
  if (!meta.count("stream_inputs_hidden")) return std::nullopt;
  StreamInputSpec s;
  s.hidden = static_cast<int>(integer(meta, "stream_inputs_hidden"));
  if (s.hidden < 1 || s.hidden > kMaxHidden) throw std::invalid_argument("metadata 'stream_inputs_hidden' must be 1..64");
  s.measures.noise_rate = s.measures.event_rate = true;
  s.measures.rate.support_us = integer(meta, "stream_noise_support_us");
  s.measures.rate.window_us = integer(meta, "stream_noise_window_us");
  if (s.measures.rate.support_us < 1 || s.measures.rate.window_us < 1) throw std::invalid_argument("metadata: the stream's noise rate needs a positive support and window");
  s.measures.support.radius = static_cast<int>(integer(meta, "stream_support_radius"));
  if (s.measures.support.radius < 1 || s.measures.support.radius > 7) throw std::invalid_argument("metadata 'stream_support_radius' must be 1..7");
  const auto it = meta.find("stream_support_windows_us");
  if (it == meta.end()) throw std::invalid_argument("metadata 'stream_support_windows_us' is missing");
  std::istringstream in(it->second);
  std::int64_t w = 0;
  while (in >> w) {
    if (w < 1 || (!s.measures.support.windows_us.empty() && w <= s.measures.support.windows_us.back()))
      throw std::invalid_argument("metadata 'stream_support_windows_us' must be positive and ascending");
    s.measures.support.windows_us.push_back(w);
  }
  if (!in.eof() || s.measures.support.windows_us.empty() || s.measures.support.windows() > SupportCountParams::kMaxWindows)
    throw std::invalid_argument("metadata 'stream_support_windows_us' = '" + it->second + "' is not 1 to 16 windows");
  s.measures.activity_bin_us = integer(meta, "stream_activity_bin_us");
  if (s.measures.activity_bin_us < 1) throw std::invalid_argument("metadata 'stream_activity_bin_us' must be positive");
  if (meta.count("stream_activity_floor_us")) s.measures.activity_floor_us = integer(meta, "stream_activity_floor_us");  // absent: raw counts
  if (s.measures.activity_floor_us < 0) throw std::invalid_argument("metadata 'stream_activity_floor_us' must not be negative");
  s.graph = metadata_flag(meta, "stream_inputs_graph");
  return s;
}

}  // namespace evd
