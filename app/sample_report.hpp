// What `train` and `model calibrate` print about a model on a graph-sample file: one split's
// confusion and accuracy per scene tag and in all, and its AUC.
#pragma once

#include <vector>

#include "io/graph_dataset.hpp"
#include "model/gnn_transformer.hpp"

namespace evd::app {

// `p`: p(real) per sample (score_graph_samples); `split`: 0 train, 1 test.
void report_split(const GnnTransformer& model, const GraphSamples& samples, const std::vector<float>& p, int split);

}  // namespace evd::app
