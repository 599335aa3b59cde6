#include <evdenoise/event.hpp>

#include <charconv>
#include <stdexcept>

namespace evd {

std::string Geometry::to_string() const {
  if (!known()) return "unknown";
  return std::to_string(width) + "x" + std::to_string(height);
}

Geometry parse_geometry(const std::string& text) {
  const auto sep = text.find_first_of("xX");
  Geometry g;
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (sep == std::string::npos) throw std::invalid_argument("geometry '" + text + "' is not WxH");
  auto a = std::from_chars(begin, begin + sep, g.width);
  auto b = std::from_chars(begin + sep + 1, end, g.height);
  if (a.ec != std::errc() || a.ptr != begin + sep || b.ec != std::errc() || b.ptr != end ||
      !g.known() || g.width > 32767 || g.height > 32767) {
    throw std::invalid_argument("geometry '" + text + "' is not WxH with 1..32767 each");
  }
  return g;
}

void EventChunk::append(const EventChunk& other) {
  const bool keep_labels = (has_labels() || events.empty()) && other.has_labels();
  if (!keep_labels) labels.clear();
  events.insert(events.end(), other.events.begin(), other.events.end());
  if (keep_labels) labels.insert(labels.end(), other.labels.begin(), other.labels.end());
}

}  // namespace evd
