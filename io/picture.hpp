// Pictures of event streams, written as PNG: events of a time window painted over black or over
// an APS frame, coloured by polarity, by label, by decision, or by both (the confusion classes),
// like the figures of the paper.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "io/aps_frames.hpp"
#include <evdenoise/event.hpp>

namespace evd {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes a pixel

  RgbImage() = default;
  RgbImage(int w, int h) : width(w), height(h), rgb(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0) {}
  std::uint8_t* at(int x, int y) { return &rgb[(static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)) * 3]; }
};

// Throws FormatError naming the file when it cannot be written.
void write_png(const std::string& path, const RgbImage& image);
// Any PNG as 8-bit gray (colour converted by luminance, 16-bit reduced). Throws FormatError
// naming the file when it is not a readable PNG.
ApsFrame read_png_gray(const std::string& path);

// What an event's colour says.
enum class EventClass : std::uint8_t {
  on, off,                      // no labels, no decisions: polarity
  real, noise,                  // labels
  kept, removed,                // decisions
  real_kept, real_removed,      // labels and decisions: TP, FN
  noise_kept, noise_removed,    // FP, TN
};
// What is known of an event decides its class: labels and decisions give the confusion classes,
// either alone its own pair, neither the polarity.
EventClass event_class(std::uint8_t polarity, std::optional<bool> real, std::optional<bool> kept);

struct Rgb {
  std::uint8_t r, g, b;
};
Rgb colour_of(EventClass c);
const char* describe(EventClass c);  // for legends: "real kept (TP)", ...

// A geometry-sized picture, `scale` pixels per sensor pixel: the frame (dimmed) or black, then
// the events in order, each drawn in its class's colour (a later event paints over an earlier).
RgbImage paint_events(const Geometry& geometry, std::span<const Event> events, std::span<const EventClass> classes,
                      const ApsFrame* background, int scale);

}  // namespace evd
