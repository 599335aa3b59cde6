// Grayscale APS frames recorded beside the events (AEDAT 4.0 FRME streams), for the labelling
// work that fits events to image edges.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace evd {

struct ApsFrame {
  std::int64_t t = 0;               // µs: the frame's timestamp
  std::int64_t exposure_start = 0;  // µs
  std::int64_t exposure_end = 0;    // µs
  int width = 0;
  int height = 0;
  int position_x = 0;
  int position_y = 0;
  std::vector<std::uint8_t> pixels;  // row-major 8-bit gray, width * height
};

// Calls `on_frame` for every frame of the first FRME stream of an AEDAT 4.0 file, in file order;
// returns how many there were. Colour and 16-bit frames are converted to 8-bit gray. Throws
// FormatError on bad input, after the frames before the fault were delivered.
std::size_t for_each_aps_frame(const std::string& path, const std::function<void(const ApsFrame&)>& on_frame);

}  // namespace evd
