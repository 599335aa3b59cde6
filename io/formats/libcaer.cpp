// libcaer polarity records {uint32 data; int32 timestamp}: headerless streams (formats.md §11)
// and the polarity packets of AEDAT 3.x (formats.md §2), which share the record layout.
#include <algorithm>
#include <cctype>

#include "io/detail/byte_source.hpp"
#include "io/detail/formats.hpp"
#include "io/detail/reader_base.hpp"

namespace evd::detail {
namespace {

struct PolarityRecord {
  bool valid;
  int x, y, p;
};

// bit 0 valid, bit 1 polarity, bits 16-2 y, bits 31-17 x.
PolarityRecord decode_polarity(std::uint32_t data) {
  return {(data & 1) != 0, static_cast<int>(data >> 17), static_cast<int>((data >> 2) & 0x7FFF),
          static_cast<int>((data >> 1) & 1)};
}

class LibcaerStreamReader final : public ReaderBase {
 public:
  LibcaerStreamReader(const std::string& path, const ReaderOptions& options)
      : ReaderBase(path, Format::libcaer, options), source_(path, options.buffer_bytes, options.stop), unwrap_(31) {
    file_size_ = source_.file_size();
    live_ = source_.live();
    settle_geometry({}, "headerless libcaer records");
  }
  std::uint64_t bytes_read() const override { return source_.offset(); }

 private:
  void decode(EventChunk& out, std::size_t max_events) override {
    const std::size_t want = std::min<std::size_t>(8 * max_events, 1 << 16);
    const std::size_t have = source_.fill_some(8, want);
    if (have < 8) {
      if (have > 0) fail(source_.offset(), "truncated record: " + std::to_string(have) + " of 8 bytes before end of file");
      finished_ = true;
      return;
    }
    const std::uint8_t* p = source_.data();
    const std::size_t records = have / 8;
    for (std::size_t i = 0; i < records; ++i, p += 8) {
      const auto raw_t = static_cast<std::int32_t>(load_le32(p + 4));
      if (raw_t < 0) {
        source_.consume(i * 8);
        fail(source_.offset() + 4, "negative timestamp " + std::to_string(raw_t) + " (libcaer keeps 31 bits)");
      }
      const std::int64_t t = unwrap_(raw_t, stats_.wraps);
      const PolarityRecord r = decode_polarity(load_le32(p));
      if (!r.valid) {
        ++stats_.skipped["invalid records (valid bit clear)"];
        continue;
      }
      admit(out, t, r.x, r.y, r.p);
    }
    source_.consume(records * 8);
  }

  ByteSource source_;
  CounterUnwrapper unwrap_;
};

Geometry geometry_from_device(std::string device) {
  std::transform(device.begin(), device.end(), device.begin(), [](unsigned char c) { return std::toupper(c); });
  if (device.find("DVS128") != std::string::npos) return {128, 128};
  if (device.find("DAVIS240") != std::string::npos) return {240, 180};
  if (device.find("DAVIS346") != std::string::npos) return {346, 260};
  if (device.find("DVXPLORER") != std::string::npos || device.find("DAVIS640") != std::string::npos) return {640, 480};
  return {};
}

const char* caer_type_name(int type) {
  static const char* names[] = {"special", "polarity", "frame", "imu6", "imu9", "sample", "ear", "config",
                                "point1d", "point2d", "point3d", "point4d", "spike", "matrix4x4"};
  return type >= 0 && type < 14 ? names[type] : "unknown type";
}

class Aedat3Reader final : public ReaderBase {
 public:
  Aedat3Reader(const std::string& path, const ReaderOptions& options)
      : ReaderBase(path, Format::aedat3, options), source_(path, options.buffer_bytes, options.stop) {
    file_size_ = source_.file_size();
    live_ = source_.live();
    const std::string first = source_.read_line();
    if (first.rfind("#!AER-DAT3.", 0) != 0) fail(0, "no '#!AER-DAT3.x' line");
    flip_y_ = first.rfind("#!AER-DAT3.0", 0) == 0;  // AEDAT 3.0 has a lower-left origin
    Geometry from_file;
    while (source_.fill(1) == 1 && source_.data()[0] == '#') {
      const std::string line = source_.read_line(1 << 20);
      if (line.rfind("#!END-HEADER", 0) == 0) break;
      if (line.rfind("#Source ", 0) == 0) {
        const auto colon = line.find(':');
        if (colon == std::string::npos) continue;
        StreamDescription s;
        s.id = std::atoi(line.c_str() + 8);
        s.source = line.substr(colon + 1);
        while (!s.source.empty() && std::isspace(static_cast<unsigned char>(s.source.back()))) s.source.pop_back();
        while (!s.source.empty() && std::isspace(static_cast<unsigned char>(s.source.front()))) s.source.erase(0, 1);
        s.type = "caer";
        s.name = s.source;
        s.geometry = geometry_from_device(s.source);
        if (!from_file.known()) from_file = s.geometry;
        streams_.push_back(s);
      }
    }
    settle_geometry(from_file, "the '#Source' lines");
  }
  std::uint64_t bytes_read() const override { return source_.offset(); }

 private:
  void decode(EventChunk& out, std::size_t max_events) override {
    if (remaining_in_packet_ == 0 && !next_polarity_packet()) {
      finished_ = true;
      return;
    }
    const std::size_t take = std::min<std::size_t>(max_events, remaining_in_packet_);
    const std::size_t bytes = take * event_size_;
    if (source_.fill(bytes) < bytes) fail(source_.offset(), "packet body truncated by end of file");
    const std::uint8_t* p = source_.data();
    for (std::size_t i = 0; i < take; ++i, p += event_size_) {
      const PolarityRecord r = decode_polarity(load_le32(p));
      const auto ts = static_cast<std::int32_t>(load_le32(p + 4));
      if (!r.valid) {
        ++stats_.skipped["invalid polarity events"];
        continue;
      }
      const std::int64_t t = (overflow_ << 31) | (ts & 0x7FFFFFFF);
      admit(out, t, r.x, flip_y_ ? geometry_.height - 1 - r.y : r.y, r.p);
    }
    source_.consume(bytes);
    remaining_in_packet_ -= take;
    if (remaining_in_packet_ == 0 && !source_.skip(padding_after_events_))
      fail(source_.offset(), "packet body truncated by end of file");
  }

  // Walks packet headers, skipping other sources and types, until a polarity packet of the
  // chosen source; false at end of file.
  bool next_polarity_packet() {
    for (;;) {
      const std::uint64_t at = source_.offset();
      const std::size_t have = source_.fill(28);
      if (have == 0) return false;
      if (have < 28) fail(at, "truncated packet header: " + std::to_string(have) + " of 28 bytes");
      const std::uint8_t* h = source_.data();
      const int type = static_cast<std::int16_t>(load_le16(h));
      const int source_id = static_cast<std::int16_t>(load_le16(h + 2));
      const auto size = static_cast<std::int32_t>(load_le32(h + 4));
      const auto ts_offset = static_cast<std::int32_t>(load_le32(h + 8));
      const auto overflow = static_cast<std::int32_t>(load_le32(h + 12));
      const auto capacity = static_cast<std::int32_t>(load_le32(h + 16));
      const auto number = static_cast<std::int32_t>(load_le32(h + 20));
      if (size <= 0 || capacity < 0 || number < 0 || number > capacity)
        fail(at, "bad packet header (eventSize " + std::to_string(size) + ", capacity " + std::to_string(capacity) +
                     ", number " + std::to_string(number) + ")");
      const std::uint64_t body = static_cast<std::uint64_t>(size) * static_cast<std::uint64_t>(capacity);
      if (at + 28 + body > file_size_) fail(at, "packet body of " + std::to_string(body) + " bytes runs past end of file");
      source_.consume(28);
      const bool our_source = source_id_ < 0 || source_id == source_id_;
      if (type == 0 && our_source) check_specials(number, size, at + 28);
      if (type != 1 || !our_source) {
        stats_.skipped[std::string(caer_type_name(type)) + " packets"] += 1;
        source_.skip(body);
        continue;
      }
      if (size < 8 || ts_offset != 4) fail(at, "polarity packet with eventSize " + std::to_string(size) + " and TS offset " + std::to_string(ts_offset));
      source_id_ = source_id;
      event_size_ = static_cast<std::size_t>(size);
      overflow_ = overflow;
      remaining_in_packet_ = static_cast<std::size_t>(number);
      padding_after_events_ = body - static_cast<std::uint64_t>(number) * event_size_;
      if (number == 0) {
        source_.skip(body);
        continue;
      }
      return true;
    }
  }

  // A TIMESTAMP_RESET restarts device time: this reader fails there rather than emit a jump back.
  void check_specials(std::int32_t number, std::int32_t size, std::uint64_t body_at) {
    const std::size_t bytes = static_cast<std::size_t>(number) * static_cast<std::size_t>(size);
    if (source_.fill(bytes) < bytes) fail(body_at, "special packet truncated by end of file");
    for (std::int32_t i = 0; i < number; ++i) {
      const std::uint32_t data = load_le32(source_.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(size));
      if ((data & 1) && ((data >> 1) & 0x7F) == 1)
        fail(body_at + static_cast<std::uint64_t>(i) * static_cast<std::uint64_t>(size),
             "TIMESTAMP_RESET special event after " + std::to_string(stats_.events) +
                 " events: device time restarts at 0; split the recording there");
    }
  }

  ByteSource source_;
  bool flip_y_ = false;
  int source_id_ = -1;
  std::size_t event_size_ = 8;
  std::int64_t overflow_ = 0;
  std::size_t remaining_in_packet_ = 0;
  std::uint64_t padding_after_events_ = 0;
};

}  // namespace

std::unique_ptr<EventReader> make_libcaer_reader(const std::string& path, const ReaderOptions& options) {
  return std::make_unique<LibcaerStreamReader>(path, options);
}
std::unique_ptr<EventReader> make_aedat3_reader(const std::string& path, const ReaderOptions& options) {
  return std::make_unique<Aedat3Reader>(path, options);
}

}  // namespace evd::detail
