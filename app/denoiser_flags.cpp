#include "app/denoiser_flags.hpp"

#include "model/gnn_transformer.hpp"
#include <evdenoise/denoiser.hpp>
#include <evdenoise/event_filter.hpp>

namespace evd::app {

std::string default_model_path() {
  try {
    return shipped_model_path();
  } catch (const ModelError& e) {
    throw CLI::RequiredError(std::string("--model or --filter (") + e.what() + ")");
  }
}

void DenoiserFlags::add_to(CLI::App& c) {
  auto* m = c.add_option("--model", model, "model file (.safetensors; default: the shipped model, data/models/default.safetensors)");
  auto* f = c.add_option("--filter", filter,
                         "a classical filter instead of the model: baf, nnb, liu, khodamoradi, yang, stcf, refractory, hotpixel, "
                         "with :key=value parameters, several chained with commas (e.g. hotpixel,stcf:k=3,dt=2000)");
  m->excludes(f);
  f->excludes(m);
  c.add_option("--mode", mode, "batch (micro-batches) or sequential (one event at a time)")->check(CLI::IsMember({"batch", "sequential"}))->capture_default_str();
  c.add_option("--batch", batch, "events per micro-batch")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  c.add_option("--threads", threads, "threads that denoise: the reading one among them, or beside them under --overload shed or drop (a live source's, which mostly waits)")->check(CLI::Range(1, 256))->capture_default_str();
  c.add_option("--shards", shards, "index shards (default: one per thread in batch mode, one in sequential mode)")->check(CLI::Range(0, 256));
  c.add_option("--tile-width", tile_width, "sensor columns per index tile")->check(CLI::Range(1, 1 << 16))->capture_default_str();
  c.add_option("--in-flight", in_flight, "chunks inside the pipeline at most (0: 32 under --overload block, of 4 x batch x shards events; 128 under shed and drop, of batch x shards)")->check(CLI::Range(0, 1 << 16))->capture_default_str();
  c.add_option("--deadline-us", deadline_us, "a partial micro-batch older than this is sent")->check(CLI::Range(0, 60'000'000))->capture_default_str();
  c.add_option("--threshold", threshold, "keep when p(real) >= this (default: the model's)")->check(CLI::Range(0.0, 1.0));
  c.add_flag("--no-hot-pixel-memory", no_hot_pixel_memory, "decide without the model's hot-pixel memory (the removal of every event of a pixel the model keeps removing)");
  c.add_option("--overload", overload,
               "when the source outruns the pipeline (batch mode): block (wait; the default for files and pipes), shed (decide "
               "what would miss --max-latency-ms with --fallback; the default for tcp:// sources) or drop (remove it)")
      ->check(CLI::IsMember({"block", "shed", "drop"}));
  c.add_option("--max-latency-ms", max_latency_ms, "shed and drop: the budget from an event's arrival to its decision")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  c.add_option("--fallback", fallback, "shed: the filter that decides what the model cannot in time")->capture_default_str();
}

std::shared_ptr<const GnnTransformer> DenoiserFlags::load_model() const {
  if (!filter.empty()) return nullptr;
  return std::make_shared<const GnnTransformer>(GnnTransformer::load(model_path()));
}

std::unique_ptr<Denoiser> DenoiserFlags::make(const Geometry& geometry, const std::shared_ptr<const GnnTransformer>& shared) const {
  if (!filter.empty()) return std::make_unique<Denoiser>(make_filter(filter, geometry), config(geometry));
  return std::make_unique<Denoiser>(shared, config(geometry));
}

std::string DenoiserFlags::describe(const Geometry& geometry, const std::shared_ptr<const GnnTransformer>& shared) const {
  if (!filter.empty()) return "filter " + make_filter(filter, geometry)->describe();
  const ModelSpec& s = shared->spec();
  return "model " + model_path() + " (" + s.name() + ", L " + std::to_string(s.L) +
         ", T " + std::to_string(s.T_us) + " us, N_max " + std::to_string(s.N_max) + ")";
}

std::string DenoiserFlags::model_path() const { return model.empty() ? default_model_path() : model; }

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
  c.hot_pixel_memory = !no_hot_pixel_memory;
  const std::string policy = overload.empty() ? (live_source ? "shed" : "block") : overload;
  c.overload = policy == "shed" ? Overload::shed : policy == "drop" ? Overload::drop : Overload::block;
  c.max_latency = std::chrono::microseconds(static_cast<std::int64_t>(max_latency_ms * 1000));
  c.fallback = fallback;
  return c;
}

}  // namespace evd::app
