// The shipped model's noise calibration (data/models/README.md), for benchmarks that time a
// calibrated model on random network weights: the cost does not depend on the network's weights.
#pragma once

#include "model/noise_calibration.hpp"

namespace evd::bench {

inline NoiseCalibration shipped_calibration() { return NoiseCalibration{{}, {1.1715, -0.6869, -0.0769, 1.2243}}; }

}  // namespace evd::bench
