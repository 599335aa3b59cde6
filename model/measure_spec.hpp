// What a model reads beside its graph, per event, measured over the whole sensor in stream order
// (stages/stream_measures.hpp): the stream's noise rate and event rate, the event's support
// counts and its pixel's activity against its neighbours'. A model says which it needs and how
// each is taken; the values it was trained or calibrated on hold only for the same settings.
#pragma once

#include <cstdint>

#include "model/noise_calibration.hpp"

namespace evd {

struct MeasureSpec {
  bool noise_rate = false;           // stages/noise_rate.hpp, measured by `rate`
  bool event_rate = false;           // the rate of all events over rate.window_us
  NoiseRateParams rate;
  SupportCountParams support;        // no windows: no counts
  std::int64_t activity_bin_us = 0;  // stages/pixel_activity.hpp; 0: none
  std::int64_t activity_floor_us = 0;  // > 0: counts scaled to the full window, covered time at least this; 0: raw
  bool any() const { return noise_rate || event_rate || support.windows() > 0 || activity_bin_us > 0; }
  bool operator==(const MeasureSpec&) const = default;
};

}  // namespace evd
