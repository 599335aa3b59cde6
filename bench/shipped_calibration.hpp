// The shipped model's noise calibration (data/models/README.md), read from the shipped file, for
// benchmarks that time a calibrated model on random network weights: the cost does not depend on
// the network's weights, only on the calibration's terms.
#pragma once

#include "model/gnn_transformer.hpp"

namespace evd::bench {

inline NoiseCalibration shipped_calibration() {
  static const NoiseCalibration c = *GnnTransformer::load(EVD_SOURCE_DIR "/data/models/default.safetensors").spec().calibration;
  return c;
}

}  // namespace evd::bench
