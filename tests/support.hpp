// Test helpers: where the shared recordings are, scratch files, random streams, tagged samples.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <string>

#include <evdenoise/event.hpp>
#include "io/graph_dataset.hpp"
#include "model/graph_batch.hpp"
#include <evdenoise/writer.hpp>

namespace evd::test {

// The path of `relative` under ../shared/data (or $EVD_SHARED_DATA); empty if absent.
std::string shared_data(const std::string& relative);
// The path of `relative` under ../shared (or $EVD_SHARED); empty if absent.
std::string shared_file(const std::string& relative);

// A fresh scratch directory for one test, removed by the destructor.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

// Six one-node samples for weighting tests: train holds three of 5lux (from two scenes) and one of
// shot10hz, test one more of each tag.
GraphSamples two_tag_samples();

// `n` events in time order covering the whole geometry, corners and last row/column included,
// starting at `t0` µs, with labels when asked.
EventChunk random_stream(const Geometry& g, std::size_t n, std::int64_t t0, std::uint64_t seed, bool labels);

// A batch of `n` random graphs of up to n_max nodes for the model: features in (0.05, 0.95),
// noise rates to 40 Hz, `windows` support counts per event up to max_count, and the stream
// inputs' rates and activities from a second generator (the first's draws stay as they were).
GraphBatch random_graph_batch(int n_max, std::size_t n, std::uint64_t seed, std::size_t windows = 0, int max_count = 0);

std::string read_bytes(const std::string& path);
// Writes `events` to `path` in the format its extension names; returns the file's bytes.
std::string write_events(const std::string& path, const EventChunk& events, const Geometry& g,
                         Aedat4Compression compression = Aedat4Compression::lz4);
void write_bytes(const std::string& path, const std::string& bytes);

// A TCP port of 127.0.0.1 that was free a moment ago, for a server the code under test opens.
int free_port();

// Runs a shell command; returns its exit status. With `output`, its standard output is captured
// there (otherwise discarded).
int run_command(const std::string& command, std::string* output = nullptr);
// Runs the evdenoise program with `args`; returns its exit status. With `output`, its standard
// output is captured there (standard error is discarded either way).
int run_cli(const std::string& args, std::string* output = nullptr);

}  // namespace evd::test

// Skips the current test, visibly, when a shared recording is absent.
#define EVD_REQUIRE_SHARED_FILE(var, relative)                                                \
  const std::string var = ::evd::test::shared_file(relative);                              \
  if (var.empty()) GTEST_SKIP() << "shared file absent: ../shared/" << (relative)

#define EVD_REQUIRE_SHARED(var, relative)                                                     \
  const std::string var = ::evd::test::shared_data(relative);                               \
  if (var.empty()) GTEST_SKIP() << "shared recording absent: ../shared/data/" << (relative)
