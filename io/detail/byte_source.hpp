// Private: a buffered, forward-reading view of a file with a bounded buffer, so that readers
// use constant memory whatever the file size, and always know the absolute byte offset.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace evd::detail {

class ByteSource {
 public:
  ByteSource(const std::string& path, std::size_t buffer_bytes);
  ~ByteSource();
  ByteSource(const ByteSource&) = delete;
  ByteSource& operator=(const ByteSource&) = delete;

  // Makes up to `n` bytes available from the current position (fewer only at end of file) and
  // returns how many are. The buffer grows when `n` exceeds it.
  std::size_t fill(std::size_t n);
  const std::uint8_t* data() const { return buffer_.data() + begin_; }
  std::size_t available() const { return end_ - begin_; }
  void consume(std::size_t n) { begin_ += n; }
  // Skips `n` bytes (possibly beyond the buffer); false if the file ends first.
  bool skip(std::uint64_t n);
  void seek(std::uint64_t offset);

  std::uint64_t offset() const { return buffer_offset_ + begin_; }
  std::uint64_t file_size() const { return file_size_; }
  bool at_end() { return fill(1) == 0; }
  const std::string& path() const { return path_; }

  // Reads one line up to and including '\n' (or to end of file); empty at end of file.
  std::string read_line(std::size_t max_length = 1 << 16);
  // The next line without its line ending, as a view valid until the next call; false at end of
  // file. Lines longer than `max_length` throw FormatError.
  bool next_line(std::string_view& line, std::size_t max_length = 1 << 20);

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<std::uint8_t> buffer_;
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  std::uint64_t buffer_offset_ = 0;  // file offset of buffer_[0]
  std::uint64_t file_size_ = 0;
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
