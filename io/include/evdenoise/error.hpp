// The one error type of the io layer: says which file, where in it, and what was wrong.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace evd {

class FormatError : public std::runtime_error {
 public:
  // `offset` is a byte offset into the file, or, where the format has lines, a line number
  // (the message says which).
  FormatError(std::string file, std::uint64_t offset, const std::string& problem,
              std::string unit = "byte offset");

  const std::string& file() const { return file_; }
  std::uint64_t offset() const { return offset_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  std::uint64_t offset_;
  std::string problem_;
};

}  // namespace evd
