// Prophesee files: RAW with EVT 2.0 or EVT 3.0 words (formats.md §4-6) and DAT (§7). They
// share the '%' header lines. Time is decoded as OpenEB's reference decoders do.
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <ctime>
#include <spdlog/spdlog.h>

#include "io/detail/byte_source.hpp"
#include "io/detail/file_sink.hpp"
#include "io/detail/formats.hpp"
#include "io/detail/reader_base.hpp"

namespace evd::detail {
namespace {

constexpr std::string_view kOriginKey = "evdenoise_time_origin_us";

struct PercentHeader {
  bool present = false;
  Format format = Format::unknown;
  bool evt21 = false;
  Geometry geometry;      // from "% format ...;width=;height=" or "% geometry WxH"
  Geometry from_plugin;   // from "% plugin_name"
  Geometry from_width_height;  // DAT "% Width" / "% Height"
  bool dat_version2 = false;
  std::string plugin;
  std::int64_t time_origin = 0;
};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

int to_int(std::string_view s) {
  int v = 0;
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  std::from_chars(s.data(), s.data() + s.size(), v);
  return v;
}

// Reads '%' lines: up to "% end" inclusive, else up to the first line that does not start with '%'.
PercentHeader read_percent_header(ByteSource& source) {
  PercentHeader h;
  Geometry from_format;
  Geometry from_geometry_line;
  int width = 0, height = 0;
  while (source.fill(1) == 1 && source.data()[0] == '%') {
    h.present = true;
    std::string line = source.read_line(1 << 16);
    while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
    const std::string l = lower(line);
    if (l == "% end") break;
    if (l.rfind("% format ", 0) == 0) {
      const std::string spec = l.substr(9);
      const std::string name = spec.substr(0, spec.find(';'));
      if (name == "evt3" || name == "evt3.0") h.format = Format::evt3;
      else if (name == "evt2" || name == "evt2.0") h.format = Format::evt2;
      else if (name == "evt21" || name == "evt2.1") h.evt21 = true;
      for (std::size_t pos = spec.find(';'); pos != std::string::npos; pos = spec.find(';', pos + 1)) {
        const std::string kv = spec.substr(pos + 1, spec.find(';', pos + 1) - pos - 1);
        if (kv.rfind("width=", 0) == 0) from_format.width = to_int(kv.substr(6));
        if (kv.rfind("height=", 0) == 0) from_format.height = to_int(kv.substr(7));
      }
    } else if (l.rfind("% evt ", 0) == 0 && h.format == Format::unknown && !h.evt21) {
      const std::string v = l.substr(6);
      if (v.rfind("3.0", 0) == 0) h.format = Format::evt3;
      else if (v.rfind("2.0", 0) == 0) h.format = Format::evt2;
      else if (v.rfind("2.1", 0) == 0) h.evt21 = true;
    } else if (l.rfind("% geometry ", 0) == 0) {
      try {
        from_geometry_line = parse_geometry(l.substr(11));
      } catch (const std::invalid_argument&) {
      }
    } else if (l.rfind("% plugin_name ", 0) == 0) {
      h.plugin = line.substr(14);
      if (l.find("gen41") != std::string::npos || l.find("imx636") != std::string::npos) h.from_plugin = {1280, 720};
      else if (l.find("gen31") != std::string::npos || l.find("gen3") != std::string::npos) h.from_plugin = {640, 480};
    } else if (l.rfind("% width ", 0) == 0) {
      width = to_int(l.substr(8));
    } else if (l.rfind("% height ", 0) == 0) {
      height = to_int(l.substr(9));
    } else if (l.rfind("% version 2", 0) == 0) {
      h.dat_version2 = true;
    } else if (l.rfind(std::string("% ") + std::string(kOriginKey) + " ", 0) == 0) {
      const std::string v = l.substr(3 + kOriginKey.size());
      std::from_chars(v.data(), v.data() + v.size(), h.time_origin);
    }
  }
  h.from_width_height = Geometry{width, height};
  h.geometry = from_format.known() ? from_format : from_geometry_line;
  return h;
}

// Counts of skipped word kinds, kept in an array in the hot loop and added to the stats after.
struct WordCounts {
  std::array<std::uint64_t, 16> by_type{};
  std::uint64_t before_time_high = 0;
  std::uint64_t em_events = 0;
  void flush_into(ReadStats& stats, const std::array<const char*, 16>& names) {
    for (int i = 0; i < 16; ++i)
      if (by_type[i]) stats.skipped[names[i]] += std::exchange(by_type[i], 0);
    if (before_time_high) stats.skipped["words before the first TIME_HIGH"] += std::exchange(before_time_high, 0);
    if (em_events) stats.skipped["exposure-measurement (EM) events"] += std::exchange(em_events, 0);
  }
};

class RawReader final : public ReaderBase {
 public:
  RawReader(const std::string& path, Format forced, const ReaderOptions& options)
      : ReaderBase(path, forced, options), source_(path, options.buffer_bytes, options.stop) {
    file_size_ = source_.file_size();
    live_ = source_.live();
    const PercentHeader h = read_percent_header(source_);
    if (h.evt21) fail(0, "EVT 2.1 is not supported (EVT 2.0 and 3.0 are)");
    if (h.present && h.format == Format::unknown)
      fail(0, "the RAW header names no event format ('% evt 2.0', '% evt 3.0' or '% format EVT2/EVT3')");
    if (h.format != Format::unknown) {
      if (forced != Format::unknown && forced != h.format && options.format != Format::unknown)
        spdlog::warn("{}: header says {}, reading it as that (not {})", path, format_name(h.format), format_name(forced));
      format_ = h.format;
    }
    if (format_ != Format::evt2 && format_ != Format::evt3) fail(0, "not an EVT 2.0 or EVT 3.0 stream");
    time_origin_ = h.time_origin;
    data_start_ = source_.offset();
    settle_geometry(h.geometry.known() ? h.geometry : h.from_plugin,
                    h.present ? "the RAW header (format, geometry, plugin_name)" : "a headerless stream");
  }

  std::uint64_t bytes_read() const override { return source_.offset(); }

 private:
  void decode(EventChunk& out, std::size_t max_events) override {
    if (format_ == Format::evt2) decode_evt2(out, max_events);
    else decode_evt3(out, max_events);
  }

  [[noreturn]] void fail_partial_word(std::size_t have, std::size_t word) {
    fail(source_.offset(), "truncated word: " + std::to_string(have) + " of " + std::to_string(word) + " bytes before end of file");
  }

  void decode_evt2(EventChunk& out, std::size_t max_events) {
    static const std::array<const char*, 16> names = {
        "CD", "CD", "type 0x2 words", "type 0x3 words", "type 0x4 words", "type 0x5 words", "type 0x6 words",
        "type 0x7 words", "TIME_HIGH", "type 0x9 words", "EXT_TRIGGER words", "type 0xB words", "type 0xC words",
        "IMU words", "OTHERS words", "CONTINUED words"};
    const std::size_t target = out.size() + max_events;
    while (out.size() < target) {
      if (live_ && !out.empty() && !source_.readable(4)) return;
      const std::size_t have = source_.fill_some(4, std::min<std::size_t>(4 * (target - out.size()), 1 << 16));
      if (have < 4) {
        if (have) fail_partial_word(have, 4);
        counts_.flush_into(stats_, names);
        finished_ = true;
        return;
      }
      const std::uint8_t* p = source_.data();
      const std::size_t words = have / 4;
      for (std::size_t i = 0; i < words; ++i, p += 4) {
        const std::uint32_t w = load_le32(p);
        const unsigned type = w >> 28;
        if (type <= 1) {
          if (!have_time_high_) {
            ++counts_.before_time_high;
            continue;
          }
          const std::int64_t t = time_base_ + ((w >> 22) & 0x3F) + time_origin_;
          admit(out, t, static_cast<int>((w >> 11) & 0x7FF), static_cast<int>(w & 0x7FF), static_cast<int>(type));
        } else if (type == 0x8) {
          std::int64_t next = (std::int64_t{w & 0x0FFFFFFF} << 6) + loops_ * (std::int64_t{1} << 34);
          if (have_time_high_ && next < time_base_ && time_base_ - next >= (((std::int64_t{1} << 28) - 1) << 6) - 10 * 64) {
            ++loops_;
            ++stats_.wraps;
            next += std::int64_t{1} << 34;
          }
          time_base_ = next;
          have_time_high_ = true;
        } else {
          ++counts_.by_type[type];
        }
      }
      source_.consume(words * 4);
    }
    counts_.flush_into(stats_, names);
  }

  void decode_evt3(EventChunk& out, std::size_t max_events) {
    static const std::array<const char*, 16> names = {
        "ADDR_Y", "ADDR_Y (EM)", "ADDR_X", "VECT_BASE_X", "VECT_12", "VECT_8", "TIME_LOW", "CONTINUED_4 words",
        "TIME_HIGH", "type 0x9 words", "EXT_TRIGGER words", "type 0xB words", "type 0xC words", "type 0xD words",
        "OTHERS words", "CONTINUED_12 words"};
    const std::size_t target = out.size() + max_events;
    while (out.size() < target) {
      if (live_ && !out.empty() && !source_.readable(2)) return;
      const std::size_t have = source_.fill_some(2, std::min<std::size_t>(2 * (target - out.size()), 1 << 16));
      if (have < 2) {
        if (have) fail_partial_word(have, 2);
        counts_.flush_into(stats_, names);
        if (!have_time_high_ && source_.offset() > data_start_)
          fail(data_start_, "no TIME_HIGH word in the whole stream: events cannot be timed");
        finished_ = true;
        return;
      }
      const std::uint8_t* p = source_.data();
      const std::size_t words = have / 2;
      std::size_t i = 0;
      for (; i < words && out.size() < target; ++i, p += 2) {
        const std::uint16_t w = load_le16(p);
        const unsigned type = w >> 12;
        if (type == 0x8) {
          evt3_time_high(w);
          continue;
        }
        if (!have_time_high_) {
          ++counts_.before_time_high;
          continue;
        }
        switch (type) {
          case 0x0:
            y_ = w & 0x7FF;
            em_ = false;
            break;
          case 0x1:
            y_ = w & 0x7FF;
            em_ = true;
            break;
          case 0x2:
            if (em_) ++counts_.em_events;
            else admit(out, t_ + time_origin_, w & 0x7FF, y_, (w >> 11) & 1);
            break;
          case 0x3:
            base_x_ = w & 0x7FF;
            vect_polarity_ = (w >> 11) & 1;
            break;
          case 0x4:
          case 0x5: {
            const int bits = type == 0x4 ? 12 : 8;
            const unsigned mask = w & (type == 0x4 ? 0xFFFu : 0xFFu);
            if (em_) {
              counts_.em_events += static_cast<unsigned>(__builtin_popcount(mask));
            } else {
              for (unsigned m = mask; m; m &= m - 1)
                admit(out, t_ + time_origin_, base_x_ + __builtin_ctz(m), y_, vect_polarity_);
            }
            base_x_ += bits;
            break;
          }
          case 0x6: {
            const int low = w & 0xFFF;
            // TIME_LOW may step back a little (per-source order), but a large fall with no
            // TIME_HIGH between means TIME_HIGH words are missing: the times would be wrong.
            if (low + 2048 < last_time_low_)
              fail(source_.offset() + i * 2,
                   "TIME_LOW fell from " + std::to_string(last_time_low_) + " to " + std::to_string(low) +
                       " with no TIME_HIGH between: TIME_HIGH words are missing");
            last_time_low_ = low;
            t_ = time_base_ + low;
            break;
          }
          default:
            ++counts_.by_type[type];
        }
      }
      source_.consume(i * 2);
    }
    counts_.flush_into(stats_, names);
  }

  void evt3_time_high(std::uint16_t w) {
    std::int64_t next = (std::int64_t{w & 0xFFF} << 12) + loops_ * (std::int64_t{1} << 24);
    if (have_time_high_ && next < time_base_ && time_base_ - next >= 4095 * 4096 - 10 * 4096) {
      ++loops_;
      ++stats_.wraps;
      next += std::int64_t{1} << 24;
    }
    time_base_ = next;
    t_ = time_base_;
    last_time_low_ = -1;
    have_time_high_ = true;
  }

  ByteSource source_;
  std::int64_t time_origin_ = 0;
  std::uint64_t data_start_ = 0;
  bool have_time_high_ = false;
  std::int64_t time_base_ = 0;
  std::int64_t loops_ = 0;
  WordCounts counts_;
  // EVT 3.0 decoder state
  std::int64_t t_ = 0;
  int last_time_low_ = -1;
  int y_ = 0;
  bool em_ = false;
  int base_x_ = 0;
  int vect_polarity_ = 0;
};

std::string today() {
  std::time_t now = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", std::gmtime(&now));
  return buf;
}

class Evt2Writer final : public EventWriter {
 public:
  Evt2Writer(const std::string& path, const WriterOptions& options) : sink_(path), geometry_(options.geometry) {
    if (geometry_.width > 2048 || geometry_.height > 2048)
      throw FormatError(path, 0, "EVT 2.0 holds at most 2048x2048, not " + geometry_.to_string());
  }

  void write(const EventChunk& chunk) override {
    if (chunk.empty()) return;  // the header waits for the first event: it fixes the time origin
    if (!header_written_) write_header(chunk);
    std::vector<std::uint8_t> bytes;
    bytes.reserve(chunk.size() * 4 + 64);
    std::uint8_t word[4];
    for (const Event& e : chunk.events) {
      check_event(sink_.path(), geometry_, e, events_written_);
      clock_.check(sink_.path(), e.t, events_written_);
      const std::int64_t rel = e.t - clock_.origin();
      if (!any_time_high_ || rel - last_high_t_ >= 64) {
        const auto put_time_high = [&](std::uint32_t high) {
          store_le32(word, (0x8u << 28) | high);
          bytes.insert(bytes.end(), word, word + 4);
        };
        // A reader sees the 2^34 us loop only as a near-full drop of TIME_HIGH; a gap across the
        // loop gets the last and first TIME_HIGH of the period, as a live sensor would send them.
        if (any_time_high_)
          for (std::int64_t loop = (last_high_t_ >> 34) + 1; loop <= (rel >> 34); ++loop) {
            put_time_high(0x0FFFFFFF);
            put_time_high(0);
          }
        put_time_high(static_cast<std::uint32_t>((rel >> 6) & 0x0FFFFFFF));
        last_high_t_ = rel & ~std::int64_t{63};
        any_time_high_ = true;
      }
      const std::uint32_t w = (std::uint32_t{e.p != 0} << 28) | (static_cast<std::uint32_t>(rel & 0x3F) << 22) |
                              (static_cast<std::uint32_t>(e.x) << 11) | static_cast<std::uint32_t>(e.y);
      store_le32(word, w);
      bytes.insert(bytes.end(), word, word + 4);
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
    const std::string g = geometry_.to_string();
    std::string h = "% date " + today() + "\n% evt 2.0\n% format EVT2;width=" + std::to_string(geometry_.width) +
                    ";height=" + std::to_string(geometry_.height) + "\n% geometry " + g +
                    "\n% integrator_name evdenoise\n";
    if (clock_.origin() != 0) h += "% " + std::string(kOriginKey) + " " + std::to_string(clock_.origin()) + "\n";
    h += "% end\n";
    sink_.write(h);
  }

  FileSink sink_;
  Geometry geometry_;
  bool header_written_ = false;
  bool any_time_high_ = false;
  CounterClock clock_{"EVT 2.0", 34, false};  // TIME_HIGH words carry the loop, whatever the gap
  std::int64_t last_high_t_ = 0;
};

class DatReader final : public ReaderBase {
 public:
  DatReader(const std::string& path, const ReaderOptions& options)
      : ReaderBase(path, Format::dat, options), source_(path, options.buffer_bytes, options.stop), unwrap_(32) {
    file_size_ = source_.file_size();
    live_ = source_.live();
    const PercentHeader h = read_percent_header(source_);
    if (!h.present || !h.dat_version2) fail(0, "no '% Version 2' header line: not a Prophesee DAT file");
    time_origin_ = h.time_origin;
    const std::uint64_t at = source_.offset();
    if (source_.fill(2) < 2) fail(at, "file ends before the event type and size bytes");
    const int type = source_.data()[0];
    const int size = source_.data()[1];
    source_.consume(2);
    if (type != 0 && type != 12) fail(at, "event type " + std::to_string(type) + " is not CD (0 Event2d or 12 EventCD)");
    if (size != 8) fail(at + 1, "event size " + std::to_string(size) + " is not 8");
    settle_geometry(h.from_width_height, "the DAT header (% Width, % Height)");
  }
  std::uint64_t bytes_read() const override { return source_.offset(); }

 private:
  void decode(EventChunk& out, std::size_t max_events) override {
    const std::size_t have = source_.fill_some(8, std::min<std::size_t>(8 * max_events, 1 << 16));
    if (have < 8) {
      if (have) fail(source_.offset(), "truncated record: " + std::to_string(have) + " of 8 bytes before end of file");
      finished_ = true;
      return;
    }
    const std::uint8_t* p = source_.data();
    const std::size_t records = have / 8;
    for (std::size_t i = 0; i < records; ++i, p += 8) {
      const std::int64_t t = unwrap_(load_le32(p), stats_.wraps) + time_origin_;
      const std::uint32_t w = load_le32(p + 4);
      admit(out, t, static_cast<int>(w & 0x3FFF), static_cast<int>((w >> 14) & 0x3FFF), static_cast<int>(w >> 28));
    }
    source_.consume(records * 8);
  }

  ByteSource source_;
  CounterUnwrapper unwrap_;
  std::int64_t time_origin_ = 0;
};

class DatWriter final : public EventWriter {
 public:
  DatWriter(const std::string& path, const WriterOptions& options) : sink_(path), geometry_(options.geometry) {
    if (geometry_.width > 16384 || geometry_.height > 16384)
      throw FormatError(path, 0, "DAT holds at most 16384x16384, not " + geometry_.to_string());
  }

  void write(const EventChunk& chunk) override {
    if (chunk.empty()) return;  // the header waits for the first event: it fixes the time origin
    if (!header_written_) write_header(chunk);
    std::vector<std::uint8_t> bytes(chunk.size() * 8);
    std::uint8_t* p = bytes.data();
    for (const Event& e : chunk.events) {
      check_event(sink_.path(), geometry_, e, events_written_);
      clock_.check(sink_.path(), e.t, events_written_);
      store_le32(p, static_cast<std::uint32_t>(e.t - clock_.origin()));
      store_le32(p + 4, (std::uint32_t{e.p != 0} << 28) | (static_cast<std::uint32_t>(e.y) << 14) |
                            static_cast<std::uint32_t>(e.x));
      p += 8;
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
    std::string h = "% Data file containing EventCD events\n% Version 2\n% Date " + today() +
                    "\n% Width " + std::to_string(geometry_.width) + "\n% Height " + std::to_string(geometry_.height) + "\n";
    if (clock_.origin() != 0) h += "% " + std::string(kOriginKey) + " " + std::to_string(clock_.origin()) + "\n";
    h.push_back(12);  // EventCD
    h.push_back(8);   // bytes per event
    sink_.write(h);
  }

  FileSink sink_;
  Geometry geometry_;
  bool header_written_ = false;
  CounterClock clock_{"DAT", 32, true};
};

}  // namespace

std::unique_ptr<EventReader> make_raw_reader(const std::string& path, Format format, const ReaderOptions& options) {
  return std::make_unique<RawReader>(path, format, options);
}
std::unique_ptr<EventWriter> make_evt2_writer(const std::string& path, const WriterOptions& options) {
  return std::make_unique<Evt2Writer>(path, options);
}
std::unique_ptr<EventReader> make_dat_reader(const std::string& path, const ReaderOptions& options) {
  return std::make_unique<DatReader>(path, options);
}
std::unique_ptr<EventWriter> make_dat_writer(const std::string& path, const WriterOptions& options) {
  return std::make_unique<DatWriter>(path, options);
}

}  // namespace evd::detail
