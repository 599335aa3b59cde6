#include "io/detail/file_sink.hpp"

#include <cerrno>
#include <cstring>

#include <sys/stat.h>

#include <evdenoise/error.hpp>
#include <evdenoise/format.hpp>

namespace evd::detail {

FileSink::FileSink(const std::string& path) : path_(path) {
  if (endpoint_of(path) == Endpoint::standard_stream) {
    file_ = stdout;
    seekable_ = false;
  } else if (endpoint_of(path) != Endpoint::file) {
    throw FormatError(path, 0, "only AEDAT 4.0 (--to aedat4) can be served on the network");
  } else {
    file_ = std::fopen(path.c_str(), "wb");
    if (!file_) throw FormatError(path, 0, std::string("cannot create: ") + std::strerror(errno));
    struct stat st{};
    seekable_ = ::fstat(::fileno(file_), &st) == 0 && S_ISREG(st.st_mode);
  }
  buffer_.reserve(1 << 20);
}

FileSink::~FileSink() {
  if (file_ && file_ != stdout) std::fclose(file_);
}

void FileSink::flush_through() {
  flush();
  if (file_ && std::fflush(file_) != 0) throw FormatError(path_, written_, std::string("write failed: ") + std::strerror(errno));
}

void FileSink::write(const void* data, std::size_t n) {
  if (!file_) throw FormatError(path_, written_, "write after close");
  const char* p = static_cast<const char*>(data);
  if (buffer_.size() + n > buffer_.capacity()) flush();
  if (n >= buffer_.capacity()) {
    if (std::fwrite(p, 1, n, file_) != n) throw FormatError(path_, written_, std::string("write failed: ") + std::strerror(errno));
  } else {
    buffer_.insert(buffer_.end(), p, p + n);
  }
  written_ += n;
}

void FileSink::flush() {
  if (buffer_.empty()) return;
  if (std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size())
    throw FormatError(path_, written_, std::string("write failed: ") + std::strerror(errno));
  buffer_.clear();
}

void FileSink::patch(std::uint64_t offset, const void* data, std::size_t n) {
  if (!seekable_) throw FormatError(path_, offset, "cannot patch the header of a stream");
  flush();
  std::fflush(file_);
  if (std::fseek(file_, static_cast<long>(offset), SEEK_SET) != 0 || std::fwrite(data, 1, n, file_) != n)
    throw FormatError(path_, offset, "cannot patch the header");
  std::fseek(file_, 0, SEEK_END);
}

void FileSink::close() {
  if (!file_) return;
  flush();
  const bool ok = file_ == stdout ? std::fflush(file_) == 0 : std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok) throw FormatError(path_, written_, std::string("close failed: ") + std::strerror(errno));
}

void CounterClock::start(const std::string& path, const EventChunk& first) {
  if (first.empty()) return;
  const std::int64_t t = first.events[0].t;
  if (t < 0) throw FormatError(path, 0, std::string(format_) + " cannot hold negative times", "event index");
  origin_ = t - t % (std::int64_t{1} << bits_);
  previous_ = t;
}

void CounterClock::check(const std::string& path, std::int64_t t, std::uint64_t index) {
  if (t < previous_) throw FormatError(path, index, std::string(format_) + " needs events in time order", "event index");
  if (gaps_limited_ && t - previous_ >= (std::int64_t{1} << (bits_ - 1)))
    throw FormatError(path, index,
                      std::string(format_) + " needs gaps below 2^" + std::to_string(bits_ - 1) + " us (its " +
                          std::to_string(bits_) + "-bit counter wraps)",
                      "event index");
  previous_ = t;
}

void check_event(const std::string& path, const Geometry& geometry, const Event& e, std::uint64_t index) {
  if (!geometry.contains(e.x, e.y))
    throw FormatError(path, index,
                      "event (" + std::to_string(e.x) + ", " + std::to_string(e.y) + ") lies outside the geometry " +
                          geometry.to_string(),
                      "event index");
}

}  // namespace evd::detail
