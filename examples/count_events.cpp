// Reads any supported event file chunk by chunk and prints what it holds.
// Usage: count_events FILE [WxH]
#include <cstdio>

#include <evdenoise/reader.hpp>
#include <evdenoise/summary.hpp>

int main(int argc, char** argv) {
  if (argc < 2) return std::fprintf(stderr, "usage: %s FILE [WxH]\n", argv[0]), 1;
  evd::ReaderOptions options;
  if (argc > 2) options.geometry = evd::parse_geometry(argv[2]);  // for files that give none
  try {
    auto reader = evd::open_reader(argv[1], options);
    evd::StreamSummary summary;
    evd::EventChunk chunk;
    while (reader->read(chunk)) summary.add(chunk);
    std::printf("%s: %s %s, %llu events over %.3f s, %llu ON\n", argv[1], evd::format_name(reader->format()).data(),
                reader->geometry().to_string().c_str(), static_cast<unsigned long long>(summary.events),
                static_cast<double>(summary.duration_us()) * 1e-6, static_cast<unsigned long long>(summary.on));
  } catch (const evd::FormatError& e) {
    return std::fprintf(stderr, "%s\n", e.what()), 2;
  }
}
