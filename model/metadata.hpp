// A model file's metadata values read as numbers, with errors that name the key and the value.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <string>

namespace evd {

// The integer at `key`, within [lowest, highest]; throws std::invalid_argument when it is missing
// (the message says what it `goes_with`), not an integer or out of range.
std::int64_t metadata_integer(const std::map<std::string, std::string>& meta, const std::string& key, const std::string& goes_with,
                              std::int64_t lowest = std::numeric_limits<std::int64_t>::min(),
                              std::int64_t highest = std::numeric_limits<std::int64_t>::max());

// The finite number at `key`, within [lowest, highest], or `absent` when the key is not there;
// throws std::invalid_argument when it is not a number or out of range.
double metadata_real(const std::map<std::string, std::string>& meta, const std::string& key, double absent, double lowest, double highest);

// The flag at `key`: "1" true, "0" or absent false; throws std::invalid_argument for anything else.
bool metadata_flag(const std::map<std::string, std::string>& meta, const std::string& key);

}  // namespace evd
