// Text and CSV events: "t x y p [label]" per line (formats.md §8).
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <spdlog/spdlog.h>

#include "io/detail/byte_source.hpp"
#include "io/detail/file_sink.hpp"
#include "io/detail/formats.hpp"
#include "io/detail/reader_base.hpp"

namespace evd::detail {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t'; }

// Splits `line` into at most `max` fields; returns how many (max + 1 means too many).
int split_fields(std::string_view line, char comma, std::string_view* fields, int max) {
  int n = 0;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i >= line.size()) break;
    std::size_t j = i;
    while (j < line.size() && !is_space(line[j]) && line[j] != comma) ++j;
    if (n == max) return max + 1;
    fields[n++] = line.substr(i, j - i);
    while (j < line.size() && is_space(line[j])) ++j;
    if (j < line.size() && line[j] == comma) ++j;
    i = j;
  }
  return n;
}

template <class Int>
bool parse_int(std::string_view s, Int& value) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  return ec == std::errc() && ptr == s.data() + s.size();
}

// Decimal seconds to µs, rounded to nearest (never truncated: formats.md pitfall 11).
bool parse_seconds(std::string_view s, std::int64_t& us) {
  if (s.find_first_of("eE") != std::string_view::npos) {
    double v = 0;
    auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v) || std::fabs(v) > 9e12) return false;
    us = std::llround(v * 1e6);
    return true;
  }
  bool negative = false;
  if (!s.empty() && (s[0] == '-' || s[0] == '+')) {
    negative = s[0] == '-';
    s.remove_prefix(1);
  }
  const std::size_t dot = s.find('.');
  const std::string_view whole = s.substr(0, dot);
  const std::string_view frac = dot == std::string_view::npos ? std::string_view() : s.substr(dot + 1);
  if (whole.empty() && frac.empty()) return false;
  std::int64_t seconds = 0;
  if (!whole.empty() && (!parse_int(whole, seconds) || seconds > 9'000'000'000'000 || seconds < 0)) return false;
  std::int64_t micros = 0;
  for (std::size_t i = 0; i < frac.size(); ++i) {
    const char c = frac[i];
    if (c < '0' || c > '9') return false;
    if (i < 6) micros = micros * 10 + (c - '0');
    if (i == 6 && c >= '5') ++micros;
  }
  for (std::size_t i = frac.size(); i < 6; ++i) micros *= 10;
  us = seconds * 1'000'000 + micros;
  if (negative) us = -us;
  return true;
}

class TextReader final : public ReaderBase {
 public:
  TextReader(const std::string& path, Format format, const ReaderOptions& options)
      : ReaderBase(path, format, options), source_(path, options.buffer_bytes, options.stop),
        comma_(format == Format::csv ? ',' : '\0') {
    file_size_ = source_.file_size();
    live_ = source_.live();
    Geometry from_file;
    std::string_view line;
    while (source_.next_line(line)) {
      ++line_number_;
      if (line.empty() || line[0] == '#') {
        parse_comment_geometry(line, from_file);
        continue;
      }
      std::string_view f[6];
      const int n = split_fields(line, comma_, f, 5);
      std::uint32_t w = 0, h = 0;
      if (n == 2 && !from_file.known() && parse_int(f[0], w) && parse_int(f[1], h)) {
        from_file = Geometry{static_cast<int>(w), static_cast<int>(h)};
        continue;
      }
      if (n >= 1 && !f[0].empty() && ((f[0][0] >= 'a' && f[0][0] <= 'z') || (f[0][0] >= 'A' && f[0][0] <= 'Z')))
        continue;  // a column header such as "t,x,y,p"
      first_line_.assign(line);
      first_line_number_ = line_number_;
      if (n < 4 || n > 5) fail_line(line_number_, "expected 4 or 5 fields (t x y p [label]), found " + std::to_string(n));
      has_labels_ = n == 5;
      seconds_ = options.time_unit == TimeUnit::seconds ||
                 (options.time_unit == TimeUnit::automatic && f[0].find_first_of(".eE") != std::string_view::npos);
      if (options.time_unit == TimeUnit::automatic)
        spdlog::debug("{}: timestamps read as {}", path, seconds_ ? "seconds" : "microseconds");
      break;
    }
    settle_geometry(from_file, "the text header (a '# geometry WxH' comment or a 'W H' first line)");
    if (first_line_number_ == 0) finished_ = true;
  }

  std::uint64_t bytes_read() const override { return source_.offset(); }

 private:
  void decode(EventChunk& out, std::size_t max_events) override {
    if (first_line_number_ != 0) {
      parse_event(first_line_, first_line_number_, out);
      first_line_number_ = 0;
      --max_events;
    }
    std::string_view line;
    const std::size_t target = out.size() + max_events;
    while (out.size() < target) {
      if (live_ && !out.empty() && !source_.readable(1)) return;
      if (!source_.next_line(line)) {
        finished_ = true;
        return;
      }
      ++line_number_;
      if (line.empty() || line[0] == '#') continue;
      parse_event(line, line_number_, out);
    }
  }

  void parse_event(std::string_view line, std::uint64_t number, EventChunk& out) {
    std::string_view f[6];
    const int n = split_fields(line, comma_, f, 5);
    if (n != (has_labels_ ? 5 : 4))
      fail_line(number, "expected " + std::to_string(has_labels_ ? 5 : 4) + " fields, found " + std::to_string(n));
    std::int64_t t = 0;
    int x = 0, y = 0, p = 0, label = 1;
    if (!(seconds_ ? parse_seconds(f[0], t) : parse_int(f[0], t)))
      fail_line(number, "column 1: '" + std::string(f[0]) + "' is not a time in " + (seconds_ ? "seconds" : "integer microseconds"));
    if (!parse_int(f[1], x)) fail_line(number, "column 2: x '" + std::string(f[1]) + "' is not an integer");
    if (!parse_int(f[2], y)) fail_line(number, "column 3: y '" + std::string(f[2]) + "' is not an integer");
    if (!parse_int(f[3], p) || p < -1 || p > 1)
      fail_line(number, "column 4: polarity '" + std::string(f[3]) + "' is not 0, 1 or -1");
    if (has_labels_) {
      if (!parse_int(f[4], label) || label < 0 || label > 1)
        fail_line(number, "column 5: label '" + std::string(f[4]) + "' is not 0 or 1");
      admit(out, t, x, y, p == 1, static_cast<std::uint8_t>(label));
    } else {
      admit(out, t, x, y, p == 1);
    }
  }

  static void parse_comment_geometry(std::string_view line, Geometry& g) {
    constexpr std::string_view key = "# geometry ";
    if (line.substr(0, key.size()) != key) return;
    try {
      g = parse_geometry(std::string(line.substr(key.size())));
    } catch (const std::invalid_argument&) {
    }
  }

  [[noreturn]] void fail_line(std::uint64_t line, const std::string& problem) const {
    throw FormatError(path_, line, problem, "line");
  }

  ByteSource source_;
  char comma_;
  bool seconds_ = false;
  std::uint64_t line_number_ = 0;
  std::string first_line_;
  std::uint64_t first_line_number_ = 0;
};

template <class Int>
void append_number(std::string& out, Int value) {
  char buf[24];
  const auto result = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, result.ptr);
}

class TextWriter final : public EventWriter {
 public:
  TextWriter(const std::string& path, Format format, const WriterOptions& options)
      : sink_(path), csv_(format == Format::csv), labels_(options.write_labels), geometry_(options.geometry) {
    if (!geometry_.known()) throw FormatError(path, 0, "text writer needs a geometry");
    std::string header = "# geometry " + geometry_.to_string() + "\n";
    if (csv_) {
      header += "t_us,x,y,p";
    } else {
      header += "# evdenoise events: t[s] x y p";
    }
    header_base_ = header;
  }

  void write(const EventChunk& chunk) override {
    const bool with_labels = labels_ && chunk.has_labels();
    if (!header_written_) {
      std::string h = header_base_ + (with_labels ? (csv_ ? ",label" : " label") : "") + "\n";
      sink_.write(h.data(), h.size());
      header_written_ = true;
      with_labels_ = with_labels;
    }
    const char sep = csv_ ? ',' : ' ';
    std::string text;
    text.reserve(chunk.size() * 32);
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      const Event& e = chunk.events[i];
      check_event(sink_.path(), geometry_, e, events_written_);
      if (csv_) {
        append_number(text, e.t);
      } else {  // seconds with exactly six decimals: exact microseconds
        const std::uint64_t magnitude = e.t < 0 ? 0 - static_cast<std::uint64_t>(e.t) : static_cast<std::uint64_t>(e.t);
        if (e.t < 0) text.push_back('-');
        append_number(text, magnitude / 1'000'000);
        text.push_back('.');
        const std::uint64_t micros = magnitude % 1'000'000;
        for (std::uint64_t div = 100'000; div > 0; div /= 10) text.push_back(static_cast<char>('0' + micros / div % 10));
      }
      text.push_back(sep);
      append_number(text, e.x);
      text.push_back(sep);
      append_number(text, e.y);
      text.push_back(sep);
      text.push_back(e.p != 0 ? '1' : '0');
      if (with_labels_) {
        text.push_back(sep);
        text.push_back(!chunk.has_labels() || chunk.labels[i] != 0 ? '1' : '0');
      }
      text.push_back('\n');
      ++events_written_;
    }
    sink_.write(text);
  }

  void flush() override { sink_.flush_through(); }

  void close() override {
    if (!header_written_) write(EventChunk{});
    sink_.close();
  }

 private:
  FileSink sink_;
  bool csv_;
  bool labels_;
  Geometry geometry_;
  std::string header_base_;
  bool header_written_ = false;
  bool with_labels_ = false;
};

}  // namespace

std::unique_ptr<EventReader> make_text_reader(const std::string& path, Format format, const ReaderOptions& options) {
  return std::make_unique<TextReader>(path, format, options);
}

std::unique_ptr<EventWriter> make_text_writer(const std::string& path, Format format, const WriterOptions& options) {
  return std::make_unique<TextWriter>(path, format, options);
}

}  // namespace evd::detail
