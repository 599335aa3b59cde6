#include "io/detail/byte_source.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <evdenoise/error.hpp>
#include <evdenoise/format.hpp>
#include "io/detail/socket.hpp"

namespace evd::detail {

ByteSource::ByteSource(const std::string& path, std::size_t buffer_bytes, const std::atomic<bool>* stop)
    : path_(path), stop_(stop), buffer_(buffer_bytes < 4096 ? 4096 : buffer_bytes) {
  switch (endpoint_of(path)) {
    case Endpoint::standard_stream:
      fd_ = STDIN_FILENO;
      owns_fd_ = false;
      break;
    case Endpoint::tcp_connect: fd_ = connect_tcp(path, std::chrono::seconds(10), stop_); break;
    case Endpoint::tcp_listen: throw FormatError(path, 0, "a tcp-listen:// address is an output; read from tcp://HOST:PORT");
    case Endpoint::file:
      fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
      if (fd_ < 0) throw FormatError(path, 0, std::string("cannot open: ") + std::strerror(errno));
      break;
  }
  struct stat st{};
  if (::fstat(fd_, &st) == 0 && S_ISREG(st.st_mode)) {
    file_size_ = static_cast<std::uint64_t>(st.st_size);
  } else if (::fstat(fd_, &st) == 0 && S_ISDIR(st.st_mode)) {
    ::close(fd_);
    fd_ = -1;
    throw FormatError(path, 0, "cannot open: it is a directory");
  } else {
    live_ = true;
  }
}

ByteSource::~ByteSource() {
  if (fd_ >= 0 && owns_fd_) ::close(fd_);
}

std::size_t ByteSource::read_once(bool wait) {
  if (eof_ || end_ == buffer_.size()) return 0;
  if (live_ && (stop_ || !wait)) {
    // Wait in slices so that a stop request is seen within a tenth of a second.
    for (;;) {
      if (stop_ && stop_->load(std::memory_order_relaxed)) {
        eof_ = true;
        return 0;
      }
      pollfd p{fd_, POLLIN, 0};
      const int ready = ::poll(&p, 1, wait ? 100 : 0);
      if (ready > 0) break;
      if (ready < 0 && errno != EINTR) throw FormatError(path_, offset(), std::string("cannot read: ") + std::strerror(errno));
      if (ready == 0 && !wait) return 0;
    }
  }
  for (;;) {
    const ssize_t got = ::read(fd_, buffer_.data() + end_, buffer_.size() - end_);
    if (got > 0) {
      end_ += static_cast<std::size_t>(got);
      return static_cast<std::size_t>(got);
    }
    if (got == 0) {
      eof_ = true;
      return 0;
    }
    if (errno == EINTR) {
      if (stop_ && stop_->load(std::memory_order_relaxed)) {
        eof_ = true;
        return 0;
      }
      continue;
    }
    if (errno == ECONNRESET) {  // the sender went away: the stream ends where it broke off
      eof_ = true;
      return 0;
    }
    throw FormatError(path_, offset() + available(), std::string("cannot read: ") + std::strerror(errno));
  }
}

void ByteSource::compact(std::size_t n) {
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, available());
    buffer_offset_ += begin_;
    end_ -= begin_;
    begin_ = 0;
  }
  if (n > buffer_.size()) buffer_.resize(n);
}

std::size_t ByteSource::fill(std::size_t n) {
  if (available() >= n) return n;
  compact(n);
  while (end_ < n && read_once(true) > 0) {
  }
  return available() < n ? available() : n;
}

std::size_t ByteSource::fill_some(std::size_t min, std::size_t n) {
  if (!live_) return fill(n);
  if (available() >= n) return n;
  compact(n);
  while (end_ < min && read_once(true) > 0) {
  }
  if (end_ < n) read_once(false);
  return available() < n ? available() : n;
}

bool ByteSource::readable(std::size_t n) {
  if (!live_ || available() >= n || eof_) return true;
  compact(n);
  return read_once(false) > 0 || eof_;
}

bool ByteSource::skip(std::uint64_t n) {
  if (n <= available()) {
    consume(static_cast<std::size_t>(n));
    return true;
  }
  if (live_) {
    while (n > 0) {
      if (fill(1) == 0) return false;
      const std::size_t take = n < available() ? static_cast<std::size_t>(n) : available();
      consume(take);
      n -= take;
    }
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
  if (live_) throw FormatError(path_, this->offset(), "cannot seek in a stream to byte " + std::to_string(offset));
  ::lseek(fd_, static_cast<off_t>(offset), SEEK_SET);
  buffer_offset_ = offset;
  begin_ = end_ = 0;
  eof_ = false;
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
    if (fill(searched + 1) <= searched) {  // the stream ends inside this line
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
