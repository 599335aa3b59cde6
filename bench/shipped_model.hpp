// The shipped model's form (data/models/README.md) read from the shipped file, for benchmarks
// that time it on random network weights: the cost does not depend on the network's weights, only
// on its architecture, what it reads beside its graph and how it decides.
#pragma once

#include "model/gnn_transformer.hpp"

namespace evd::bench {

inline const GnnTransformer& shipped_model() {
  static const GnnTransformer m = GnnTransformer::load(EVD_SOURCE_DIR "/data/models/default.safetensors");
  return m;
}

// The shipped model's architecture with random weights (seed 1).
inline GnnTransformer shipped_form() {
  ModelSpec spec = shipped_model().spec();
  spec.extra_metadata.clear();
  return GnnTransformer::random(spec, 1);
}

}  // namespace evd::bench
