// APS frames from wherever they are kept: an AEDAT 4.0 recording's FRME stream, or a folder of
// PNG files with an index.csv of `t_us,file` lines (what `evdenoise simulate` writes beside its
// events as OUT.frames/).
#pragma once

#include <string>
#include <vector>

#include "io/aps_frames.hpp"

namespace evd {

// All frames, in time order. Throws FormatError naming the file (and the index line) when the
// source is unreadable or holds no frames.
std::vector<ApsFrame> load_frames(const std::string& path);

}  // namespace evd
