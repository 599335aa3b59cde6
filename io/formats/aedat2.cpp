// jAER AEDAT 2.0: '#' header lines, then big-endian {int32 address, int32 timestamp} records
// (formats.md §1). Coordinates are flipped to a top-left origin for both chip layouts.
#include <algorithm>
#include <cctype>
#include <charconv>
#include <spdlog/spdlog.h>

#include "io/detail/byte_source.hpp"
#include "io/detail/file_sink.hpp"
#include "io/detail/formats.hpp"
#include "io/detail/reader_base.hpp"

namespace evd::detail {
namespace {

constexpr std::string_view kTimeOriginKey = "# evdenoise-time-origin-us ";
constexpr std::string_view kNoiseLabelKey = "# evdenoise-bit10-noise-label";
constexpr std::string_view kGeometryKey = "# geometry ";

enum class ChipLayout { davis, dvs128 };

struct DecodedAddress {
  int x, y, p;
  bool is_dvs;
  bool bit10;
};

// The address layouts of formats.md §1, with the flip to top-left: x = W-1-raw_x, y = H-1-raw_y.
DecodedAddress decode_davis_address(std::uint32_t a, const Geometry& g) {
  const int raw_y = static_cast<int>((a >> 22) & 0x1FF);
  const int raw_x = static_cast<int>((a >> 12) & 0x3FF);
  return {g.width - 1 - raw_x, g.height - 1 - raw_y, static_cast<int>((a >> 11) & 1), (a >> 31) == 0,
          ((a >> 10) & 1) != 0};
}
std::uint32_t encode_davis_address(const Event& e, const Geometry& g, bool noise) {
  const auto raw_x = static_cast<std::uint32_t>(g.width - 1 - e.x);
  const auto raw_y = static_cast<std::uint32_t>(g.height - 1 - e.y);
  return (raw_y << 22) | (raw_x << 12) | (std::uint32_t{e.p != 0} << 11) | (std::uint32_t{noise} << 10);
}
DecodedAddress decode_dvs128_address(std::uint32_t a) {
  const int raw_y = static_cast<int>((a >> 8) & 0x7F);
  const int raw_x = static_cast<int>((a >> 1) & 0x7F);
  return {127 - raw_x, 127 - raw_y, static_cast<int>((a & 1) == 0), ((a >> 15) & 1) == 0, false};
}
std::uint32_t encode_dvs128_address(const Event& e) {
  const auto raw_x = static_cast<std::uint32_t>(127 - e.x);
  const auto raw_y = static_cast<std::uint32_t>(127 - e.y);
  return (raw_y << 8) | (raw_x << 1) | std::uint32_t{e.p == 0};
}

Geometry davis_geometry_from_chip(std::string chip) {
  std::transform(chip.begin(), chip.end(), chip.begin(), [](unsigned char c) { return std::tolower(c); });
  if (chip.find("346") != std::string::npos) return {346, 260};
  if (chip.find("240") != std::string::npos) return {240, 180};
  if (chip.find("640") != std::string::npos) return {640, 480};
  return {};
}

std::string trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  return std::string(s);
}

class Aedat2Reader final : public ReaderBase {
 public:
  Aedat2Reader(const std::string& path, const ReaderOptions& options)
      : ReaderBase(path, Format::aedat2, options), source_(path, options.buffer_bytes, options.stop), unwrap_(32) {
    file_size_ = source_.file_size();
    live_ = source_.live();
    const std::string first = source_.read_line();
    if (first.rfind("#!AER-DAT2", 0) != 0) {
      if (first.rfind("#!AER-DAT", 0) == 0) fail(0, "not AEDAT 2.0 but '" + trim(first) + "'");
      fail(0, "no '#!AER-DAT2.0' line: AEDAT 1.0 (16-bit addresses) and other files are not AEDAT 2.0");
    }
    std::string chip;
    Geometry from_file;
    bool noise_labels = false;
    while (source_.fill(1) == 1 && source_.data()[0] == '#') {
      const std::string line = source_.read_line(1 << 20);
      const std::string_view v(line);
      if (v.rfind("# AEChip:", 0) == 0) chip = trim(v.substr(9));
      if (v.rfind(kTimeOriginKey, 0) == 0) {
        const std::string value = trim(v.substr(kTimeOriginKey.size()));
        const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), time_origin_);
        if (ec != std::errc() || end != value.data() + value.size())
          fail(source_.offset() - line.size(), "bad time origin '" + value + "' in the header");
      }
      if (v.rfind(kNoiseLabelKey, 0) == 0) noise_labels = true;
      if (v.rfind(kGeometryKey, 0) == 0) {
        try {
          from_file = parse_geometry(trim(v.substr(kGeometryKey.size())));
        } catch (const std::invalid_argument&) {
        }
      }
      if (v.rfind("#End Of ASCII Header", 0) == 0) break;
    }
    const bool dvs128 = chip.size() >= 6 && chip.compare(chip.size() - 6, 6, "DVS128") == 0;
    layout_ = dvs128 ? ChipLayout::dvs128 : ChipLayout::davis;
    if (dvs128) from_file = {128, 128};
    if (!from_file.known()) from_file = davis_geometry_from_chip(chip);
    settle_geometry(from_file, chip.empty() ? "the header (no '# AEChip:' line)" : "the chip class '" + chip + "'");
    if (layout_ == ChipLayout::dvs128 && !(geometry_ == Geometry{128, 128}))
      fail(0, "a DVS128 file has a 128x128 sensor, not " + geometry_.to_string());
    bit10_noise_ = layout_ == ChipLayout::davis && (options.bit10 == Bit10Meaning::noise_label || noise_labels);
    has_labels_ = bit10_noise_;
    streams_.push_back({0, "DVS", chip.empty() ? "events" : chip, geometry_, chip});
  }

  std::uint64_t bytes_read() const override { return source_.offset(); }

 private:
  void decode(EventChunk& out, std::size_t max_events) override {
    const std::size_t target = out.size() + max_events;
    while (out.size() < target) {
      if (live_ && !out.empty() && !source_.readable(8)) return;
      const std::size_t want = std::min<std::size_t>(8 * (target - out.size()), 1 << 16);
      const std::size_t have = source_.fill_some(8, want);
      if (have < 8) {
        if (have > 0)
          fail(source_.offset(), "truncated record: " + std::to_string(have) + " of 8 bytes before end of file");
        finished_ = true;
        return;
      }
      const std::uint8_t* p = source_.data();
      const std::size_t records = have / 8;
      for (std::size_t i = 0; i < records; ++i, p += 8) {
        const std::uint32_t address = load_be32(p);
        const std::int64_t t = unwrap_(load_be32(p + 4), stats_.wraps) + time_origin_;
        const DecodedAddress a = layout_ == ChipLayout::davis ? decode_davis_address(address, geometry_)
                                                              : decode_dvs128_address(address);
        if (!a.is_dvs) {
          ++stats_.skipped[layout_ == ChipLayout::davis ? "aps or imu samples" : "external events"];
          continue;
        }
        if (bit10_noise_) {
          admit(out, t, a.x, a.y, a.p, a.bit10 ? kNoise : kReal);
        } else if (a.bit10) {
          ++stats_.skipped["special events (bit 10)"];
        } else {
          admit(out, t, a.x, a.y, a.p);
        }
      }
      source_.consume(records * 8);
    }
  }

  ByteSource source_;
  CounterUnwrapper unwrap_;
  ChipLayout layout_ = ChipLayout::davis;
  bool bit10_noise_ = false;
  std::int64_t time_origin_ = 0;
};

class Aedat2Writer final : public EventWriter {
 public:
  Aedat2Writer(const std::string& path, const WriterOptions& options)
      : sink_(path), geometry_(options.geometry), write_labels_(options.write_labels) {
    layout_ = geometry_ == Geometry{128, 128} ? ChipLayout::dvs128 : ChipLayout::davis;
    if (layout_ == ChipLayout::davis && (geometry_.width > 1024 || geometry_.height > 512))
      throw FormatError(path, 0, "AEDAT 2.0 DAVIS addresses hold at most 1024x512, not " + geometry_.to_string());
  }

  void write(const EventChunk& chunk) override {
    if (chunk.empty()) return;  // the header waits for the first event: it fixes the time origin
    if (!header_written_) write_header(chunk);
    std::uint8_t record[8];
    std::vector<std::uint8_t> bytes;
    bytes.reserve(chunk.size() * 8);
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      const Event& e = chunk.events[i];
      check_event(sink_.path(), geometry_, e, events_written_);
      clock_.check(sink_.path(), e.t, events_written_);
      const bool noise = labels_in_file_ && chunk.has_labels() && chunk.labels[i] == kNoise;
      const std::uint32_t address =
          layout_ == ChipLayout::davis ? encode_davis_address(e, geometry_, noise) : encode_dvs128_address(e);
      store_be32(record, address);
      store_be32(record + 4, static_cast<std::uint32_t>(e.t - clock_.origin()));
      bytes.insert(bytes.end(), record, record + 8);
      ++events_written_;
    }
    sink_.write(bytes.data(), bytes.size());
  }

  void flush() override { sink_.flush_through(); }

  void close() override {
    if (!header_written_) write_header(EventChunk{});
    sink_.close();
  }

 private:
  void write_header(const EventChunk& first) {
    header_written_ = true;
    clock_.start(sink_.path(), first);
    labels_in_file_ = write_labels_ && first.has_labels() && layout_ == ChipLayout::davis;
    if (write_labels_ && first.has_labels() && layout_ == ChipLayout::dvs128)
      spdlog::warn("{}: the DVS128 address has no label bit; labels are not written", sink_.path());
    std::string h = "#!AER-DAT2.0\r\n";
    h += "# This is a raw AE data file written by evdenoise\r\n";
    h += "# Data format is int32 address, int32 timestamp (8 bytes total), repeated for each event\r\n";
    h += "# Timestamps tick is 1 us\r\n";
    if (layout_ == ChipLayout::dvs128) {
      h += "# AEChip: ch.unizh.ini.jaer.chip.retina.DVS128\r\n";
    } else {
      h += "# AEChip: eu.seebetter.ini.chips.davis.Davis" +
           std::string(geometry_ == Geometry{240, 180} ? "240C" : geometry_ == Geometry{640, 480} ? "640" : "346B") + "\r\n";
    }
    h += std::string(kGeometryKey) + geometry_.to_string() + "\r\n";
    if (clock_.origin() != 0) h += std::string(kTimeOriginKey) + std::to_string(clock_.origin()) + "\r\n";
    if (labels_in_file_) h += std::string(kNoiseLabelKey) + " (bit 10 set = noise, as v2e writes it)\r\n";
    h += "#End Of ASCII Header\r\n";
    sink_.write(h);
  }

  FileSink sink_;
  Geometry geometry_;
  bool write_labels_;
  ChipLayout layout_;
  bool header_written_ = false;
  bool labels_in_file_ = false;
  CounterClock clock_{"AEDAT 2.0", 32, true};
};

}  // namespace

std::unique_ptr<EventReader> make_aedat2_reader(const std::string& path, const ReaderOptions& options) {
  return std::make_unique<Aedat2Reader>(path, options);
}
std::unique_ptr<EventWriter> make_aedat2_writer(const std::string& path, const WriterOptions& options) {
  return std::make_unique<Aedat2Writer>(path, options);
}

}  // namespace evd::detail
