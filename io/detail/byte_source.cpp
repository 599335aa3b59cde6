#include "io/detail/byte_source.hpp"

#include <cerrno>
#include <cstring>

#include <evdenoise/error.hpp>

namespace evd::detail {

ByteSource::ByteSource(const std::string& path, std::size_t buffer_bytes)
    : path_(path), buffer_(buffer_bytes < 4096 ? 4096 : buffer_bytes) {
  file_ = std::fopen(path.c_str(), "rb");
  if (!file_) throw FormatError(path, 0, std::string("cannot open: ") + std::strerror(errno));
  if (std::fseek(file_, 0, SEEK_END) == 0) {
    const long size = std::ftell(file_);
    if (size > 0) file_size_ = static_cast<std::uint64_t>(size);
  }
  std::fseek(file_, 0, SEEK_SET);
}

ByteSource::~ByteSource() {
  if (file_) std::fclose(file_);
}

std::size_t ByteSource::fill(std::size_t n) {
  if (available() >= n) return n;
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, available());
    buffer_offset_ += begin_;
    end_ -= begin_;
    begin_ = 0;
  }
  if (n > buffer_.size()) buffer_.resize(n);
  while (end_ < n) {
    const std::size_t got = std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_);
    if (got == 0) break;
    end_ += got;
  }
  return available() < n ? available() : n;
}

bool ByteSource::skip(std::uint64_t n) {
  if (n <= available()) {
    consume(static_cast<std::size_t>(n));
    return true;
  }
  const std::uint64_t target = offset() + n;
  if (target > file_size_) {
    seek(file_size_);
    return false;
  }
  seek(target);
  return true;
}

void ByteSource::seek(std::uint64_t offset) {
  if (offset >= buffer_offset_ && offset <= buffer_offset_ + end_) {
    begin_ = static_cast<std::size_t>(offset - buffer_offset_);
    return;
  }
  std::fseek(file_, static_cast<long>(offset), SEEK_SET);
  buffer_offset_ = offset;
  begin_ = end_ = 0;
}

std::string ByteSource::read_line(std::size_t max_length) {
  std::string line;
  while (line.size() < max_length) {
    if (fill(1) == 0) break;
    const auto* start = data();
    const auto* nl = static_cast<const std::uint8_t*>(std::memchr(start, '\n', available()));
    const std::size_t take = nl ? static_cast<std::size_t>(nl - start) + 1 : available();
    line.append(reinterpret_cast<const char*>(start), take);
    consume(take);
    if (nl) break;
  }
  return line;
}

bool ByteSource::next_line(std::string_view& line, std::size_t max_length) {
  std::size_t searched = 0;
  std::size_t length = 0;
  std::size_t consumed = 0;
  for (;;) {
    if (fill(searched + 1) <= searched) {  // the file ends inside this line
      if (available() == 0) return false;
      length = consumed = available();
      break;
    }
    const auto* start = data();
    const auto* nl = static_cast<const std::uint8_t*>(std::memchr(start + searched, '\n', available() - searched));
    if (nl) {
      length = static_cast<std::size_t>(nl - start);
      consumed = length + 1;
      break;
    }
    searched = available();
    if (searched > max_length)
      throw FormatError(path_, offset(), "line longer than " + std::to_string(max_length) + " bytes");
  }
  const auto* start = data();
  if (length > 0 && start[length - 1] == '\r') --length;
  line = std::string_view(reinterpret_cast<const char*>(start), length);
  consume(consumed);
  return true;
}

}  // namespace evd::detail
