#include "io/frame_source.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <evdenoise/error.hpp>
#include "io/picture.hpp"

namespace evd {

std::vector<ApsFrame> load_frames(const std::string& path) {
  std::vector<ApsFrame> frames;
  if (std::filesystem::is_directory(path)) {
    const std::filesystem::path index = std::filesystem::path(path) / "index.csv";
    std::ifstream in(index);
    if (!in) throw FormatError(index.string(), 0, "a frames folder needs an index.csv of 't_us,file' lines");
    std::string line;
    std::uint64_t number = 0;
    while (std::getline(in, line)) {
      ++number;
      if (number == 1 && line.rfind("t_us", 0) == 0) continue;
      const auto comma = line.find(',');
      if (comma == std::string::npos) throw FormatError(index.string(), number, "is not 't_us,file'", "line");
      ApsFrame f = read_png_gray((std::filesystem::path(path) / line.substr(comma + 1)).string());
      try {
        f.t = f.exposure_start = f.exposure_end = std::stoll(line.substr(0, comma));
      } catch (const std::exception&) {
        throw FormatError(index.string(), number, "has no time in microseconds before its comma", "line");
      }
      frames.push_back(std::move(f));
    }
  } else {
    for_each_aps_frame(path, [&](const ApsFrame& f) { frames.push_back(f); });
  }
  if (frames.empty()) throw FormatError(path, 0, "holds no APS frames");
  std::stable_sort(frames.begin(), frames.end(), [](const ApsFrame& a, const ApsFrame& b) { return a.t < b.t; });
  return frames;
}

}  // namespace evd
