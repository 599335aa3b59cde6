#include "io/detail/mat5_guard.hpp"

#include <zlib.h>

#include <cstring>
#include <vector>

#include "io/detail/byte_source.hpp"
#include <evdenoise/error.hpp>

namespace evd::detail {
namespace {

constexpr std::uint32_t kMiInt8 = 1, kMiInt32 = 5, kMiUint32 = 6, kMiMatrix = 14, kMiCompressed = 15;
constexpr int kMaxDepth = 16;

// Bytes of one element's content, either straight from the file or through zlib.
class Stream {
 public:
  virtual ~Stream() = default;
  virtual bool read(void* out, std::size_t n) = 0;
  virtual bool skip(std::uint64_t n) = 0;
  virtual std::uint64_t position() const = 0;  // for messages: file offset, or of the element
};

class FileStream final : public Stream {
 public:
  explicit FileStream(ByteSource& s) : s_(s) {}
  bool read(void* out, std::size_t n) override {
    if (s_.fill(n) < n) return false;
    std::memcpy(out, s_.data(), n);
    s_.consume(n);
    return true;
  }
  bool skip(std::uint64_t n) override { return s_.skip(n); }
  std::uint64_t position() const override { return s_.offset(); }

 private:
  ByteSource& s_;
};

class InflateStream final : public Stream {
 public:
  InflateStream(ByteSource& s, std::uint64_t compressed_bytes, std::uint64_t element_offset)
      : s_(s), left_(compressed_bytes), element_offset_(element_offset) {
    std::memset(&z_, 0, sizeof z_);
    ok_ = inflateInit(&z_) == Z_OK;
  }
  ~InflateStream() override { inflateEnd(&z_); }

  bool read(void* out, std::size_t n) override { return pull(static_cast<std::uint8_t*>(out), n); }
  bool skip(std::uint64_t n) override {
    std::uint8_t scratch[16384];
    while (n > 0) {
      const std::size_t k = n < sizeof scratch ? static_cast<std::size_t>(n) : sizeof scratch;
      if (!pull(scratch, k)) return false;
      n -= k;
    }
    return true;
  }
  std::uint64_t position() const override { return element_offset_; }

 private:
  bool pull(std::uint8_t* out, std::size_t n) {
    if (!ok_) return false;
    z_.next_out = out;
    z_.avail_out = static_cast<uInt>(n);
    while (z_.avail_out > 0) {
      if (z_.avail_in == 0) {
        if (left_ == 0) return false;
        const std::size_t want = left_ < 65536 ? static_cast<std::size_t>(left_) : 65536;
        const std::size_t got = s_.fill(want);
        if (got == 0) return false;
        input_.assign(s_.data(), s_.data() + got);
        s_.consume(got);
        left_ -= got;
        z_.next_in = input_.data();
        z_.avail_in = static_cast<uInt>(got);
      }
      const int r = inflate(&z_, Z_NO_FLUSH);
      if (r == Z_STREAM_END && z_.avail_out > 0) return false;
      if (r != Z_OK && r != Z_STREAM_END && r != Z_BUF_ERROR) return false;
      if (r == Z_BUF_ERROR && z_.avail_in > 0) return false;
    }
    return true;
  }

  ByteSource& s_;
  std::uint64_t left_;
  std::uint64_t element_offset_;
  z_stream z_;
  bool ok_ = false;
  std::vector<std::uint8_t> input_;
};

class Walker {
 public:
  Walker(const std::string& path, bool swap) : path_(path), swap_(swap) {}

  // One miMATRIX whose tag declared `nbytes` of content.
  void matrix(Stream& s, std::uint64_t nbytes, int depth) {
    if (depth > kMaxDepth) fail(s, "arrays nested deeper than " + std::to_string(kMaxDepth));
    std::uint64_t used = 0;
    const auto sub = [&](std::uint32_t& type, std::uint64_t& size, bool& small, std::uint8_t inline_data[4]) {
      tag(s, type, size, small, inline_data);
      const std::uint64_t total = small ? 8 : 8 + padded(size);
      if (used + total > nbytes) fail(s, "a sub-element overruns its array's declared " + std::to_string(nbytes) + " bytes");
      used += total;
    };
    std::uint32_t type;
    std::uint64_t size;
    bool small;
    std::uint8_t inline_data[4];
    sub(type, size, small, inline_data);  // array flags
    if (type != kMiUint32 || size != 8 || small) fail(s, "array flags are not 2 x miUINT32");
    std::uint32_t flags[2];
    read32(s, flags, 2);
    const std::uint32_t class_type = flags[0] & 0xFF;
    sub(type, size, small, inline_data);  // dimensions
    if (type != kMiInt32 || size % 4 != 0 || size == 0 || size > 4 * 32) fail(s, "bad dimensions element");
    long double elements = 1;
    if (small) {
      std::int32_t d;
      std::memcpy(&d, inline_data, 4);
      elements = swap32(static_cast<std::uint32_t>(d));
    } else {
      std::vector<std::uint32_t> dims(size / 4);
      read32(s, dims.data(), dims.size());
      for (auto d : dims) elements *= static_cast<std::int32_t>(d) < 0 ? 1e30L : static_cast<long double>(d);
      s.skip(padded(size) - size);
    }
    sub(type, size, small, inline_data);  // name
    if (!small && !s.skip(padded(size))) fail(s, "file ends inside an array name");
    if (class_type == 2) {  // struct: field-name length, names, then one miMATRIX per field and element
      sub(type, size, small, inline_data);
      std::uint32_t name_length = 0;
      if (small) {
        std::memcpy(&name_length, inline_data, 4);
        name_length = swap32(name_length);
      } else {
        read32(s, &name_length, 1);
        s.skip(padded(size) - 4);
      }
      sub(type, size, small, inline_data);
      if (name_length == 0) fail(s, "struct field-name length 0");
      const long double fields = small ? 0 : static_cast<long double>(size) / name_length;
      if (!small && !s.skip(padded(size))) fail(s, "file ends inside struct field names");
      const long double children = fields * elements;
      if (children * 8 > static_cast<long double>(nbytes - used)) fail(s, "struct declares more fields than its bytes hold");
      for (long double i = 0; i < children; ++i) {
        sub(type, size, small, inline_data);
        if (type != kMiMatrix || small) fail(s, "struct field is not an miMATRIX element");
        const std::uint64_t before = used;
        matrix(s, size, depth + 1);
        if (!s.skip(padded(size) - size)) fail(s, "file ends inside a struct field");
        (void)before;
      }
      return;
    }
    if (class_type >= 6 && class_type <= 15) {  // numeric: the real part's storage bounds the shape
      sub(type, size, small, inline_data);
      const long double stored = small ? 4 : static_cast<long double>(size);
      if (elements > stored) fail(s, "array of " + std::to_string(static_cast<double>(elements)) + " elements has " +
                                         std::to_string(static_cast<double>(stored)) + " bytes of data");
      if (!small && !s.skip(padded(size))) fail(s, "file ends inside array data");
    }
    if (nbytes > used && !s.skip(nbytes - used)) fail(s, "file ends inside an array");
  }

  void tag(Stream& s, std::uint32_t& type, std::uint64_t& size, bool& small, std::uint8_t inline_data[4]) {
    std::uint32_t w[2];
    if (!s.read(w, 8)) fail(s, "file ends inside an element tag");
    w[0] = swap32(w[0]);
    if (w[0] >> 16) {
      small = true;
      type = w[0] & 0xFFFF;
      size = w[0] >> 16;
      if (size > 4) fail(s, "small element declares " + std::to_string(size) + " bytes");
      std::memcpy(inline_data, &w[1], 4);
    } else {
      small = false;
      type = w[0];
      size = swap32(w[1]);
    }
  }

  void read32(Stream& s, std::uint32_t* out, std::size_t n) {
    if (!s.read(out, 4 * n)) fail(s, "file ends inside an element");
    for (std::size_t i = 0; i < n; ++i) out[i] = swap32(out[i]);
  }
  std::uint32_t swap32(std::uint32_t v) const { return swap_ ? __builtin_bswap32(v) : v; }
  static std::uint64_t padded(std::uint64_t n) { return (n + 7) & ~std::uint64_t{7}; }
  [[noreturn]] void fail(const Stream& s, const std::string& problem) const {
    throw FormatError(path_, s.position(), "MAT v5: " + problem);
  }

 private:
  std::string path_;
  bool swap_;
};

}  // namespace

void check_mat5_sizes(const std::string& path) {
  ByteSource source(path, 1 << 16);
  if (source.fill(128) < 128) throw FormatError(path, 0, "shorter than the 128-byte MAT header");
  const std::uint8_t* h = source.data();
  const bool little = h[126] == 'I' && h[127] == 'M';
  const bool big = h[126] == 'M' && h[127] == 'I';
  const unsigned version = little ? (h[124] | (h[125] << 8)) : ((h[124] << 8) | h[125]);
  if ((!little && !big) || (version != 0x0100 && version != 0x0200))
    throw FormatError(path, 124, "not a MAT v5 or v7.3 file (version and endian mark at bytes 124-127)");
  if (version == 0x0200) return;  // v7.3: HDF5 from offset 512, read by the HDF5 library
  const bool swap = big;
  source.consume(128);
  Walker walker(path, swap);
  FileStream file(source);
  while (!source.at_end()) {
    const std::uint64_t at = source.offset();
    std::uint32_t type;
    std::uint64_t size;
    bool small;
    std::uint8_t inline_data[4];
    walker.tag(file, type, size, small, inline_data);
    if (small) continue;
    if (at + 8 + size > source.file_size()) throw FormatError(path, at, "MAT v5: element of " + std::to_string(size) + " bytes runs past end of file");
    if (type == kMiCompressed) {
      InflateStream inflated(source, size, at);
      std::uint32_t inner_type;
      std::uint64_t inner_size;
      walker.tag(inflated, inner_type, inner_size, small, inline_data);
      if (inner_type == kMiMatrix && !small) walker.matrix(inflated, inner_size, 0);
      source.seek(at + 8 + size);
    } else if (type == kMiMatrix) {
      walker.matrix(file, size, 0);
      source.seek(at + 8 + ((size + 7) & ~std::uint64_t{7}));
    } else {
      source.seek(at + 8 + ((size + 7) & ~std::uint64_t{7}));
    }
    (void)kMiInt8;
  }
}

}  // namespace evd::detail
