// Private: a buffered, forward-reading view of a byte stream with a bounded buffer, so that
// readers use constant memory whatever the input's size, and always know the absolute byte
// offset. The stream is a file, standard input ("-") or a TCP connection ("tcp://HOST:PORT").
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace evd::detail {

class ByteSource {
 public:
  // `stop`, when given and set, makes a wait on a pipe or socket give up: the stream ends there.
  ByteSource(const std::string& path, std::size_t buffer_bytes, const std::atomic<bool>* stop = nullptr);
  ~ByteSource();
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;

  // Makes up to `n` bytes available from the current position (fewer only at end of stream) and
  // returns how many are. The buffer grows when `n` exceeds it.
  std::size_t fill(std::size_t n);
  // For bulk decoding: waits for at least `min` bytes (fewer only at end of stream), then returns
  // up to `n` without waiting for more. On a file the same as fill(n).
  std::size_t fill_some(std::size_t min, std::size_t n);
  // Whether `n` bytes are buffered or more can be read at once: a live decoder that holds events
  // returns them instead of waiting. Always true on a file.
  bool readable(std::size_t n);
  const std::uint8_t* data() const { return buffer_.data() + begin_; }
  std::size_t available() const { return end_ - begin_; }
  void consume(std::size_t n) { begin_ += n; }
  // Skips `n` bytes (possibly beyond the buffer); false if the stream ends first.
  bool skip(std::uint64_t n);
  // Files only; on a live stream only within what is buffered.
  void seek(std::uint64_t offset);

  std::uint64_t offset() const { return buffer_offset_ + begin_; }
  // 0 when unknown (a live stream).
  std::uint64_t file_size() const { return file_size_; }
  // A pipe or socket: its size is unknown, reads return what has arrived, it cannot seek.
  bool live() const { return live_; }
  bool at_end() { return fill(1) == 0; }
  const std::string& path() const { return path_; }

  // Reads one line up to and including '\n' (or to end of stream); empty at end of stream.
  std::string read_line(std::size_t max_length = 1 << 16);
  // The next line without its line ending, as a view valid until the next call; false at end of
  // stream. Lines longer than `max_length` throw FormatError.
  bool next_line(std::string_view& line, std::size_t max_length = 1 << 20);

 private:
  // One read(2) into the buffer's free space; 0 at end of stream (or when stopped).
  std::size_t read_once(bool wait);
  void compact(std::size_t n);

  std::string path_;
  int fd_ = -1;
  bool owns_fd_ = true;
  bool live_ = false;
  const std::atomic<bool>* stop_ = nullptr;
  std::vector<std::uint8_t> buffer_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  std::uint64_t buffer_offset_ = 0;  // stream offset of buffer_[0]
  std::uint64_t file_size_ = 0;
  bool eof_ = false;
};

// Little- and big-endian integers from unaligned bytes.
inline std::uint16_t load_le16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
inline std::uint32_t load_le32(const std::uint8_t* p) {
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
         (std::uint32_t{p[3]} << 24);
}
inline std::uint64_t load_le64(const std::uint8_t* p) {
  return std::uint64_t{load_le32(p)} | (std::uint64_t{load_le32(p + 4)} << 32);
}
inline std::uint32_t load_be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}
inline void store_le16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
inline void store_le32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void store_le64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
inline void store_be32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
}

}  // namespace evd::detail
