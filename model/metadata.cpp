#include "model/metadata.hpp"

#include <cmath>
#include <stdexcept>

namespace evd {

std::int64_t metadata_integer(const std::map<std::string, std::string>& meta, const std::string& key, const std::string& goes_with,
                              std::int64_t lowest, std::int64_t highest) {
  const auto it = meta.find(key);
  if (it == meta.end()) throw std::invalid_argument("metadata '" + key + "' is missing (" + goes_with + ")");
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(it->second, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  const bool positive = lowest == 1 && highest == std::numeric_limits<std::int64_t>::max();
  const bool bounded = lowest != std::numeric_limits<std::int64_t>::min() || highest != std::numeric_limits<std::int64_t>::max();
  if (used == 0 || used != it->second.size() || v < lowest || v > highest)
    throw std::invalid_argument("metadata '" + key + "' = '" + it->second + "' is not " +
                                (positive  ? std::string("a positive integer")
                                 : bounded ? "an integer in " + std::to_string(lowest) + ".." + std::to_string(highest)
                                           : std::string("an integer")));
  return v;
}

double metadata_real(const std::map<std::string, std::string>& meta, const std::string& key, double absent, double lowest, double highest) {
  const auto it = meta.find(key);
  if (it == meta.end()) return absent;
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(it->second, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != it->second.size() || !std::isfinite(v) || v < lowest || v > highest)
    throw std::invalid_argument("metadata '" + key + "' = '" + it->second + "' is not a number in [" + std::to_string(lowest) + ", " +
                                std::to_string(highest) + "]");
  return v;
}

bool metadata_flag(const std::map<std::string, std::string>& meta, const std::string& key) {
  const auto it = meta.find(key);
  if (it == meta.end()) return false;
  if (it->second != "0" && it->second != "1") throw std::invalid_argument("metadata '" + key + "' = '" + it->second + "' is not 0 or 1");
  return it->second == "1";
}

}  // namespace evd
