// Denoises a recording with a model file and writes the kept events, through the embedding API.
// Usage: denoise_file MODEL IN OUT
#include <cstdio>

#include "io/reader.hpp"
#include "io/writer.hpp"
#include "pipeline/denoiser.hpp"

int main(int argc, char** argv) {
  if (argc != 4) return std::fprintf(stderr, "usage: %s MODEL IN OUT\n", argv[0]), 1;
  auto model = evd::load_model(argv[1]);
  auto reader = evd::open_reader(argv[2]);
  auto writer = evd::open_writer(argv[3], {.geometry = reader->geometry()});

  evd::Denoiser denoiser(model, {.geometry = reader->geometry(), .batch_size = 256, .threads = 2});
  denoiser.set_callback([&](std::span<const evd::Event> events, std::span<const evd::Decision> decisions) {
    evd::EventChunk kept;  // called in input order, from a pipeline thread
    for (std::size_t i = 0; i < events.size(); ++i)
      if (decisions[i].keep) kept.events.push_back(events[i]);
    writer->write(kept);
  });
  for (evd::EventChunk chunk; reader->read(chunk);) denoiser.push(chunk.events);
  denoiser.flush();
  writer->close();
  std::printf("%llu events in, %llu kept\n", static_cast<unsigned long long>(denoiser.counts().in),
              static_cast<unsigned long long>(denoiser.counts().kept));
}
