// The command-line options that configure the denoiser, shared by `filter` and `bench`.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "pipeline/denoiser.hpp"

namespace evd::app {

struct DenoiserFlags {
  std::string model;
  std::string mode = "batch";
  std::size_t batch = 256;
  int threads = 2;
  int shards = 0;
  int tile_width = DenoiserConfig{}.tile_width;
  std::size_t in_flight = DenoiserConfig{}.chunks_in_flight;
  std::int64_t deadline_us = DenoiserConfig{}.deadline.count();
  float threshold = -1;

  void add_to(CLI::App& command, bool model_required = true);
  std::shared_ptr<const GnnTransformer> load_model() const;
  DenoiserConfig config(const Geometry& geometry) const;
  std::unique_ptr<Denoiser> make(const Geometry& geometry) const;
};

}  // namespace evd::app
