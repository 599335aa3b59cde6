// Private: what every writer shares: a buffered output file that can patch bytes it already
// wrote (headers, tables), or standard output ("-"), which cannot; and the check an event passes
// before it is written.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <evdenoise/event.hpp>

namespace evd::detail {

class FileSink {
 public:
  explicit FileSink(const std::string& path);
  ~FileSink();
  FileSink(const FileSink&) = delete;
  FileSink& operator=(const FileSink&) = delete;

  void write(const void* data, std::size_t n);
  void write(const std::string& s) { write(s.data(), s.size()); }
  // Overwrites bytes at an absolute offset already written; files only.
  void patch(std::uint64_t offset, const void* data, std::size_t n);
  bool seekable() const { return seekable_; }
  // Hands everything written so far to the operating system, so that a reader at the other end
  // of a pipe sees it now.
  void flush_through();
  std::uint64_t offset() const { return written_; }
  const std::string& path() const { return path_; }
  void close();

 private:
  void flush();

  std::string path_;
  std::FILE* file_ = nullptr;
  bool seekable_ = true;
  std::vector<char> buffer_;
  std::uint64_t written_ = 0;
};

// Time for formats that keep only the low `bits` of a µs counter (AEDAT 2.0, DAT: 32; EVT 2.0:
// 34). The file holds t - origin, with the origin the first event's time rounded down to a whole
// counter period, so the stored bits are those a camera's counter would show; readers add the
// origin back from a header line. Consecutive events must be in time order and, where the
// counter wraps silently, closer than half a period, or a reader could not unwrap them.
class CounterClock {
 public:
  CounterClock(const char* format, int bits, bool gaps_limited)
      : format_(format), bits_(bits), gaps_limited_(gaps_limited) {}
  // Sets the origin from the first event; throws FormatError for a negative time.
  void start(const std::string& path, const EventChunk& first);
  // Throws FormatError naming `index` when `t` cannot follow the previous event.
  void check(const std::string& path, std::int64_t t, std::uint64_t index);
  std::int64_t origin() const { return origin_; }

 private:
  const char* format_;
  int bits_;
  bool gaps_limited_;
  std::int64_t origin_ = 0;
  std::int64_t previous_ = 0;
};

// Throws FormatError (naming the event index) when `e` lies outside `geometry`.
void check_event(const std::string& path, const Geometry& geometry, const Event& e, std::uint64_t index);

}  // namespace evd::detail
