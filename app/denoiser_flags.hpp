// The command-line options that configure the denoiser, shared by `filter` and `bench`.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "pipeline/denoiser.hpp"

namespace evd::app {

struct DenoiserFlags {
  std::string model;
  std::string filter;  // a classical filter spec instead of the model
  std::string mode = "batch";
  std::size_t batch = 256;
  int threads = 2;
  int shards = 0;
  int tile_width = DenoiserConfig{}.tile_width;
  std::size_t in_flight = DenoiserConfig{}.chunks_in_flight;
  std::int64_t deadline_us = DenoiserConfig{}.deadline.count();
  float threshold = -1;

  // --model and --filter: exactly one must be given (checked when the command runs).
  void add_to(CLI::App& command);
  std::shared_ptr<const GnnTransformer> load_model() const;
  // A fresh denoiser: the model, loaded once and shared, or a new instance of the filter.
  std::unique_ptr<Denoiser> make(const Geometry& geometry, const std::shared_ptr<const GnnTransformer>& model) const;
  // What decides: "model FILE (7Q, 2 layers, ...)" or the filter with its parameters.
  std::string describe(const Geometry& geometry, const std::shared_ptr<const GnnTransformer>& model) const;
  DenoiserConfig config(const Geometry& geometry) const;
};

}  // namespace evd::app
