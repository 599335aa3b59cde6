#include "app/denoiser_flags.hpp"

namespace evd::app {

void DenoiserFlags::add_to(CLI::App& c, bool model_required) {
  auto* m = c.add_option("--model", model, "model file (.safetensors)");
  if (model_required) m->required();
  c.add_option("--mode", mode, "batch (micro-batches) or sequential (one event at a time)")->check(CLI::IsMember({"batch", "sequential"}))->capture_default_str();
  c.add_option("--batch", batch, "events per micro-batch")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  c.add_option("--threads", threads, "threads in all, the calling one included")->check(CLI::Range(1, 256))->capture_default_str();
  c.add_option("--shards", shards, "index shards (default: one per thread in batch mode, one in sequential mode)")->check(CLI::Range(0, 256));
  c.add_option("--tile-width", tile_width, "sensor columns per index tile")->check(CLI::Range(1, 1 << 16))->capture_default_str();
  c.add_option("--in-flight", in_flight, "chunks (of batch x shards events) inside the pipeline at most")->check(CLI::Range(1, 1 << 16))->capture_default_str();
  c.add_option("--deadline-us", deadline_us, "a partial micro-batch older than this is sent")->check(CLI::Range(0, 60'000'000))->capture_default_str();
  c.add_option("--threshold", threshold, "keep when p(real) >= this (default: the model's)")->check(CLI::Range(0.0, 1.0));
}

std::shared_ptr<const GnnTransformer> DenoiserFlags::load_model() const {
  return std::make_shared<const GnnTransformer>(GnnTransformer::load(model));
}

DenoiserConfig DenoiserFlags::config(const Geometry& geometry) const {
  DenoiserConfig c;
  c.geometry = geometry;
  c.mode = mode == "sequential" ? Mode::sequential : Mode::batch;
  c.batch_size = batch;
  c.threads = threads;
  c.shards = shards;
  c.tile_width = tile_width;
  c.chunks_in_flight = in_flight;
  c.deadline = std::chrono::microseconds(deadline_us);
  c.threshold = threshold;
  return c;
}

std::unique_ptr<Denoiser> DenoiserFlags::make(const Geometry& geometry) const {
  return std::make_unique<Denoiser>(load_model(), config(geometry));
}

}  // namespace evd::app
