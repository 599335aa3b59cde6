// Private: what every writer shares: a buffered output file that can patch bytes it already
// wrote (headers, tables), and the check an event passes before it is written.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "io/event.hpp"

namespace evd::detail {

class FileSink {
 public:
  explicit FileSink(const std::string& path);
  ~FileSink();
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;

  void write(const void* data, std::size_t n);
  void write(const std::string& s) { write(s.data(), s.size()); }
  // Overwrites bytes at an absolute offset already written.
  void patch(std::uint64_t offset, const void* data, std::size_t n);
  std::uint64_t offset() const { return written_; }
  const std::string& path() const { return path_; }
  void close();

 private:
  void flush();

  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  std::uint64_t written_ = 0;
};

// Throws FormatError (naming the event index) when `e` lies outside `geometry`.
void check_event(const std::string& path, const Geometry& geometry, const Event& e, std::uint64_t index);

}  // namespace evd::detail
