#include <evdenoise/format.hpp>

#include <array>
#include <cstdio>
#include <cstring>
#include <utility>

namespace evd {
namespace {

constexpr std::array<std::pair<Format, std::string_view>, 11> kNames{{
    {Format::text, "text"},
    {Format::csv, "csv"},
    {Format::aedat2, "aedat2"},
    {Format::aedat3, "aedat3"},
    {Format::aedat4, "aedat4"},
    {Format::evt2, "evt2"},
    {Format::evt3, "evt3"},
    {Format::dat, "dat"},
    {Format::hdf5, "hdf5"},
    {Format::mat, "mat"},
    {Format::libcaer, "libcaer"},
}};

bool ends_with(std::string_view s, std::string_view suffix) {
  if (s.size() < suffix.size()) return false;
  for (std::size_t i = 0; i < suffix.size(); ++i) {
    char c = s[s.size() - suffix.size() + i];
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c != suffix[i]) return false;
  }
  return true;
}

bool starts_with(std::string_view s, std::string_view prefix) { return s.substr(0, prefix.size()) == prefix; }

// Looks through leading '%' lines of a Prophesee header for what they say the body is.
Format classify_percent_header(std::string_view head) {
  bool dat_version = false;
  std::size_t pos = 0;
  while (pos < head.size() && head[pos] == '%') {
    std::size_t end = head.find('\n', pos);
    if (end == std::string_view::npos) end = head.size();
    std::string line(head.substr(pos, end - pos));
    for (auto& c : line) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    if (line.find("format evt3") != std::string::npos || line.find("evt 3.0") != std::string::npos)
      return Format::evt3;
    if (line.find("format evt2") != std::string::npos || line.find("evt 2.") != std::string::npos)
      return Format::evt2;
    if (line.find("version 2") != std::string::npos) dat_version = true;
    pos = end + 1;
  }
  return dat_version ? Format::dat : Format::unknown;
}

// Event text files have no magic: printable lines whose first data line starts like a number.
Format classify_plain_text(std::string_view head) {
  if (head.empty()) return Format::unknown;
  for (unsigned char c : head)
    if (c < 0x20 && c != '\n' && c != '\r' && c != '\t') return Format::unknown;
  std::size_t pos = 0;
  while (pos < head.size() && (head[pos] == '#' || head[pos] == '\n' || head[pos] == '\r')) {
    const std::size_t end = head.find('\n', pos);
    if (end == std::string_view::npos) return Format::unknown;
    pos = end + 1;
  }
  if (pos >= head.size()) return Format::unknown;
  std::size_t end = head.find('\n', pos);
  const std::string_view line = head.substr(pos, end == std::string_view::npos ? head.size() - pos : end - pos);
  const bool header = line.find_first_of("tT") == 0;  // a CSV column header such as "t,x,y,p"
  const char c = line[0];
  if (!header && !(c >= '0' && c <= '9') && c != '-' && c != '.') return Format::unknown;
  return line.find(',') != std::string_view::npos ? Format::csv : Format::text;
}

}  // namespace

std::string_view format_name(Format format) {
  for (const auto& [f, name] : kNames)
    if (f == format) return name;
  return "unknown";
}

std::optional<Format> parse_format(std::string_view name) {
  for (const auto& [f, n] : kNames)
    if (n == name) return f;
  return std::nullopt;
}

std::vector<Format> readable_formats() {
  std::vector<Format> all;
  for (const auto& [f, name] : kNames) all.push_back(f);
  return all;
}

bool can_write(Format format) {
  return format != Format::aedat3 && format != Format::evt3 && format != Format::libcaer &&
         format != Format::unknown;
}

bool can_write_labels(Format format) {
  return format == Format::text || format == Format::csv || format == Format::aedat2 || format == Format::hdf5 ||
         format == Format::mat;
}

std::vector<Format> writable_formats() {
  std::vector<Format> out;
  for (const auto& [f, name] : kNames)
    if (can_write(f)) out.push_back(f);
  return out;
}

Format detect_format_by_content(std::string_view head) {
  if (starts_with(head, "#!AER-DAT4.0")) return Format::aedat4;
  if (starts_with(head, "#!AER-DAT3")) return Format::aedat3;
  if (starts_with(head, "#!AER-DAT2")) return Format::aedat2;
  if (starts_with(head, "\x89HDF\r\n\x1a\n")) return Format::hdf5;
  if (starts_with(head, "MATLAB 5.0 MAT-file") || starts_with(head, "MATLAB 7.3 MAT-file")) return Format::mat;
  if (starts_with(head, "%")) return classify_percent_header(head);
  return classify_plain_text(head);
}

Format detect_format_by_extension(std::string_view path) {
  if (ends_with(path, ".libcaer-payload.bin") || ends_with(path, ".libcaer")) return Format::libcaer;
  if (ends_with(path, ".evt3-payload.bin") || ends_with(path, ".evt3")) return Format::evt3;
  if (ends_with(path, ".evt2")) return Format::evt2;
  if (ends_with(path, ".aedat4")) return Format::aedat4;
  if (ends_with(path, ".aedat") || ends_with(path, ".aedat2")) return Format::aedat2;
  if (ends_with(path, ".aedat3")) return Format::aedat3;
  if (ends_with(path, ".raw")) return Format::evt3;  // RAW without a header: Metavision's default
  if (ends_with(path, ".dat")) return Format::dat;
  if (ends_with(path, ".h5") || ends_with(path, ".hdf5")) return Format::hdf5;
  if (ends_with(path, ".mat")) return Format::mat;
  if (ends_with(path, ".csv")) return Format::csv;
  if (ends_with(path, ".txt") || ends_with(path, ".text")) return Format::text;
  return Format::unknown;
}

Endpoint endpoint_of(std::string_view location) {
  if (location == "-") return Endpoint::standard_stream;
  if (starts_with(location, "tcp://")) return Endpoint::tcp_connect;
  if (starts_with(location, "tcp-listen://")) return Endpoint::tcp_listen;
  return Endpoint::file;
}

Format detect_format(const std::string& path) {
  char head[2048];
  std::size_t got = 0;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    got = std::fread(head, 1, sizeof head, f);
    std::fclose(f);
  }
  const Format by_content = detect_format_by_content(std::string_view(head, got));
  if (by_content != Format::unknown) return by_content;
  const Format by_name = detect_format_by_extension(path);
  // A .mat that is really HDF5 (v7.3) is handled by the MAT reader: the extension says more.
  return by_name;
}

}  // namespace evd
