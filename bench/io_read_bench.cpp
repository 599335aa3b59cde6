// Reading throughput per format (events/s and bytes/s), on the same real content in every
// writable format (demo-01.aedat4 converted), and on real files of the read-only formats.
// Run: build/bench/evdenoise_bench_io --benchmark_min_time=1
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include "stages/synthetic_scene.hpp"

namespace {

const std::filesystem::path kShared = EVD_SHARED_DATA_DIR;

struct Input {
  std::string path;
  evd::ReaderOptions options;
  std::uint64_t bytes = 0;
};

// The benchmark content: the real DAVIS346 recording, or a synthetic stream when it is absent.
evd::EventChunk content() {
  const auto demo = kShared / "emlb-demo-davis346/demo-01.aedat4";
  if (std::filesystem::exists(demo)) return evd::read_all(demo.string());
  evd::SyntheticSceneConfig config;
  config.duration_s = 0.5;
  evd::SyntheticScene scene(config);
  evd::EventChunk all, chunk;
  while (scene.next(chunk)) all.append(chunk);
  all.labels.clear();
  return all;
}

std::map<std::string, Input>& inputs() {
  static std::map<std::string, Input> table = [] {
    std::map<std::string, Input> t;
    const auto dir = std::filesystem::temp_directory_path() / ("evd-bench-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    const evd::EventChunk events = content();
    for (const auto& [name, ext, compression] :
         std::vector<std::tuple<std::string, std::string, evd::Aedat4Compression>>{
             {"text", ".txt", {}}, {"csv", ".csv", {}}, {"aedat2", ".aedat", {}}, {"aedat4_none", ".aedat4", evd::Aedat4Compression::none},
             {"aedat4_lz4", ".aedat4", evd::Aedat4Compression::lz4}, {"aedat4_zstd", ".aedat4", evd::Aedat4Compression::zstd},
             {"evt2", ".raw", {}}, {"dat", ".dat", {}}, {"hdf5", ".h5", {}}, {"mat", ".mat", {}}}) {
      const std::string path = (dir / (name + ext)).string();
      evd::WriterOptions wo;
      wo.geometry = {346, 260};
      wo.aedat4_compression = compression;
      auto writer = evd::open_writer(path, wo);
      writer->write(events);
      writer->close();
      t[name] = {path, {}, std::filesystem::file_size(path)};
    }
    const auto add_real = [&](const std::string& name, const std::string& rel, evd::ReaderOptions o) {
      const auto p = kShared / rel;
      if (std::filesystem::exists(p)) t[name] = {p.string(), o, std::filesystem::file_size(p)};
    };
    evd::ReaderOptions libcaer;
    libcaer.format = evd::Format::libcaer;
    libcaer.geometry = {640, 480};
    evd::ReaderOptions davis;
    davis.geometry = {346, 260};
    add_real("real_aedat4_demo01", "emlb-demo-davis346/demo-01.aedat4", {});
    add_real("real_aedat2_edvs128", "edvs128-aedat2/DVS128-2017-03-21-short.aedat", {});
    add_real("real_evt2_sample", "prophesee-expelliarmus/evt2_sample.raw", {});
    add_real("real_evt3_sample", "prophesee-expelliarmus/evt3_sample.raw", {});
    add_real("real_libcaer_rollover", "ros-event-camera-codecs/libcaer_rollover.libcaer-payload.bin", libcaer);
    add_real("real_mat_domel_seq02", "domel-ems-gtnn/DOMEL_Seq02.mat", davis);
    return t;
  }();
  return table;
}

void BM_Read(benchmark::State& state, const std::string& name) {
  const Input& input = inputs().at(name);
  std::uint64_t events = 0;
  evd::EventChunk chunk;
  for (auto _ : state) {
    auto reader = evd::open_reader(input.path, input.options);
    while (reader->read(chunk, 65536)) events += chunk.size();
    benchmark::DoNotOptimize(chunk.events.data());
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(events));
  state.SetBytesProcessed(static_cast<std::int64_t>(input.bytes * state.iterations()));
  state.counters["events"] = static_cast<double>(events / state.iterations());
}

const bool registered = [] {
  for (const auto& [name, input] : inputs())
    benchmark::RegisterBenchmark(("BM_Read/" + name).c_str(), BM_Read, name)->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace

BENCHMARK_MAIN();
