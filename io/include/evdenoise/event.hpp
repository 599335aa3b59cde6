// The in-memory event stream that every stage exchanges.
//
// Promises: an Event is 16 bytes (the AEDAT 4.0 layout, so a packet body can be copied as is);
// time is int64 microseconds, monotonic within a stream; the origin is top-left (x = column,
// y = row); polarity is 1 for ON (brightness increase) and 0 for OFF. Labels never live inside
// an event: a chunk carries them beside its events, or not at all.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace evd {

struct Event {
  std::int64_t t = 0;  // microseconds
  std::int16_t x = 0;  // column, 0 = left
  std::int16_t y = 0;  // row, 0 = top
  std::uint8_t p = 0;  // 1 = ON, 0 = OFF
  std::uint8_t reserved[3] = {0, 0, 0};

  friend bool operator==(const Event& a, const Event& b) {
    return a.t == b.t && a.x == b.x && a.y == b.y && a.p == b.p;
  }
};
static_assert(sizeof(Event) == 16, "Event must match the 16-byte AEDAT 4.0 layout");

// Per-event ground truth, as the labelled datasets use it.
enum Label : std::uint8_t { kNoise = 0, kReal = 1 };

struct Geometry {
  int width = 0;
  int height = 0;

  bool known() const { return width > 0 && height > 0; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  std::string to_string() const;  // "346x260", or "unknown"
  friend bool operator==(const Geometry&, const Geometry&) = default;
};

// Who decided an event: the denoiser itself, or, when a live source outran it, its overload
// policy (DenoiserConfig::overload): the fallback filter (shed) or nobody (dropped, keep = 0).
enum DecidedBy : std::uint8_t { kByDenoiser = 0, kShed = 1, kDropped = 2 };

// What a denoiser decided about one event.
struct Decision {
  // p(real) for the model; at an adaptive operating point against the stream's cut in force, so
  // that 0.5 is the decision everywhere (and halved when the hot-pixel memory removes the event);
  // a filter's support in [0, 1]
  float score = 0.f;
  std::uint8_t keep = 0;  // 1: real activity, kept
  std::uint8_t valid = 1; // 0: outside the geometry, never scored (keep = 0)
  std::uint8_t by = kByDenoiser;  // DecidedBy
};

// Parses "WxH" (e.g. "346x260"); throws std::invalid_argument on anything else.
Geometry parse_geometry(const std::string& text);

// A run of consecutive events of one stream. `labels` is empty, or holds one label per event.
struct EventChunk {
  std::vector<Event> events;
  std::vector<std::uint8_t> labels;

  std::size_t size() const { return events.size(); }
  bool empty() const { return events.empty(); }
  bool has_labels() const { return !labels.empty(); }
  void clear() {
    events.clear();
    labels.clear();
  }
  // Appends all of `other`; labels survive only when both sides have them (or this is empty).
  void append(const EventChunk& other);
};

}  // namespace evd
