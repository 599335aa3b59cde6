// The stream the stage benchmarks run on: the real DAVIS346 recording demo-01.aedat4 from
// ../shared/data, or, without it, the synthetic scene, loaded once.
#pragma once

#include <filesystem>
#include <vector>

#include <evdenoise/reader.hpp>
#include "stages/synthetic_scene.hpp"

namespace evd::bench {

inline const std::vector<Event>& demo_recording() {
  static const std::vector<Event> events = [] {
    const std::filesystem::path demo = std::filesystem::path(EVD_SHARED_DATA_DIR) / "emlb-demo-davis346/demo-01.aedat4";
    if (std::filesystem::exists(demo)) return read_all(demo.string()).events;
    SyntheticScene scene({});
    EventChunk all, c;
    while (scene.next(c)) all.append(c);
    return all.events;
  }();
  return events;
}

}  // namespace evd::bench
