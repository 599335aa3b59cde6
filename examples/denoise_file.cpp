// Denoises a recording and writes the kept events, through the embedding API.
// Usage: denoise_file [MODEL] IN OUT   (no MODEL: the shipped one)
#include <cstdio>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include <evdenoise/denoiser.hpp>

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) return std::fprintf(stderr, "usage: %s [MODEL] IN OUT\n", argv[0]), 1;
  const char* in = argv[argc - 2];
  const char* out = argv[argc - 1];
  auto model = evd::load_model(argc == 4 ? argv[1] : evd::shipped_model_path());
  auto reader = evd::open_reader(in);
  auto writer = evd::open_writer(out, {.geometry = reader->geometry()});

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
