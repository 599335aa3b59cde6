#include <evdenoise/error.hpp>

namespace evd {

FormatError::FormatError(std::string file, std::uint64_t offset, const std::string& problem,
                         std::string unit)
    : std::runtime_error(file + ": " + unit + " " + std::to_string(offset) + ": " + problem),
      file_(std::move(file)),
      offset_(offset),
      problem_(problem) {}

}  // namespace evd
