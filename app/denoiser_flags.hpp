// The command-line options that configure the denoiser, shared by `filter` and `bench`.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include <evdenoise/denoiser.hpp>

namespace evd::app {

// The shipped model (shipped_model_path(): under the installed prefix, or in the source tree); a
// command-line error naming every place looked at when it is in none.
std::string default_model_path();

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
  bool no_hot_pixel_memory = false;
  std::string overload;  // empty: shed for a network source, block otherwise
  double max_latency_ms = 20;
  std::string fallback = DenoiserConfig{}.fallback;
  bool live_source = false;  // a source that cannot wait (tcp://); set by the command before make()

  // --model or --filter; with neither, the shipped model (default_model_path()).
  void add_to(CLI::App& command);
  std::shared_ptr<const GnnTransformer> load_model() const;
  std::string model_path() const;  // --model, or the shipped model
  // A fresh denoiser: the model, loaded once and shared, or a new instance of the filter.
  std::unique_ptr<Denoiser> make(const Geometry& geometry, const std::shared_ptr<const GnnTransformer>& model) const;
  // What decides: "model FILE (7Q, 2 layers, ...)" or the filter with its parameters.
  std::string describe(const Geometry& geometry, const std::shared_ptr<const GnnTransformer>& model) const;
  DenoiserConfig config(const Geometry& geometry) const;
};

}  // namespace evd::app
