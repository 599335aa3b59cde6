// `evdenoise dataset build OUT.h5 SCENE[@TAG]...`: balanced graph samples from labelled
// streams, the paper's way (per scene, as many real as noise events; an 80/20 split by seed),
// into the file the trainer and evaluator read (io/graph_dataset.hpp).
#include <cstdio>

#include "app/commands.hpp"
#include "app/reader_flags.hpp"
#include "io/graph_dataset.hpp"
#include "io/reader.hpp"
#include "stages/graph_sampling.hpp"

namespace evd::app {

Runner add_dataset_command(CLI::App& app) {
  auto* dataset = app.add_subcommand("dataset", "graph-sample datasets for training and evaluation");
  dataset->require_subcommand(1);
  auto* cmd = dataset->add_subcommand("build", "sample labelled streams into a graph-sample file");
  struct Args {
    std::string out;
    std::vector<std::string> scenes;
    std::size_t per_class = 4000;
    double train = 0.8;
    std::uint64_t seed = 1;
    Window window;
    NoiseRateParams noise;
    SupportCountParams support = SupportCountParams::standard();
    std::int64_t activity_bin_us = std::int64_t{1} << 17;
    ReaderFlags reader;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("OUT", a->out, "graph-sample file (.h5)")->required();
  cmd->add_option("SCENES", a->scenes, "labelled event files, each optionally @TAG (a light level, a noise rate: for reports)")->required();
  cmd->add_option("--per-class", a->per_class, "real and as many noise events per scene (the paper: 4000)")->capture_default_str();
  cmd->add_option("--train", a->train, "fraction of each scene's samples for training")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  cmd->add_option("--seed", a->seed, "random seed for the choice and the split")->capture_default_str();
  cmd->add_option("--L", a->window.L, "volume half-width, pixels")->capture_default_str();
  cmd->add_option("--T-us", a->window.T_us, "volume depth, microseconds")->capture_default_str();
  cmd->add_option("--N-max", a->window.N_max, "nodes per graph")->capture_default_str();
  cmd->add_option("--noise-support-us", a->noise.support_us, "noise rate: an event no 8-neighbour preceded this recently is unsupported")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 29))
      ->capture_default_str();
  cmd->add_option("--noise-window-us", a->noise.window_us, "noise rate: unsupported events are counted over this trailing window")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40))
      ->capture_default_str();
  cmd->add_option("--support-radius", a->support.radius, "support counts over a (2R+1)^2 square, 1..7; 0: none")
      ->check(CLI::Range(0, 7))
      ->capture_default_str();
  cmd->add_option("--support-windows-us", a->support.windows_us, "support counts: their windows, ascending, 1 to 16 of them")
      ->expected(1, 16)
      ->capture_default_str();
  cmd->add_option("--activity-bin-us", a->activity_bin_us, "pixel activity: events of a pixel and its neighbours counted over two bins of this length")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40))
      ->capture_default_str();
  a->reader.add_to(*cmd);
  return [a]() {
    GraphSamples samples;
    samples.L = a->window.L;
    samples.T_us = a->window.T_us;
    samples.N_max = a->window.N_max;
    for (std::size_t s = 0; s < a->scenes.size(); ++s) {
      std::string path = a->scenes[s], tag;
      if (const auto at = path.rfind('@'); at != std::string::npos) {
        tag = path.substr(at + 1);
        path = path.substr(0, at);
      }
      // Pass 1: the labels, to choose from; pass 2: the graphs of the chosen events.
      std::vector<std::uint8_t> labels;
      {
        auto reader = open_reader(path, a->reader.options());
        EventChunk chunk;
        while (reader->read(chunk)) {
          if (!chunk.empty() && !chunk.has_labels()) throw CLI::ValidationError("SCENES", path + " has no labels");
          labels.insert(labels.end(), chunk.labels.begin(), chunk.labels.end());
        }
      }
      const std::uint64_t scene_seed = a->seed * 1000003 + s;
      const auto chosen = choose_balanced(labels, a->per_class, scene_seed);
      if (chosen.size() < 2 * a->per_class)
        std::fprintf(stderr, "warning: %s has only %zu events of its smaller class; took as many of each\n", path.c_str(), chosen.size() / 2);
      auto reader = open_reader(path, a->reader.options());
      append_graph_samples(*reader, chosen, a->window, static_cast<std::uint16_t>(s), a->train, scene_seed, samples, a->noise,
                           a->support.radius > 0 ? a->support : SupportCountParams{}, a->activity_bin_us);
      samples.scenes.push_back({path, tag});
      std::printf("scene %zu %s%s%s: %zu events, %zu sampled (half real)\n", s, path.c_str(), tag.empty() ? "" : " @", tag.c_str(),
                  labels.size(), chosen.size());
    }
    write_graph_samples(a->out, samples);
    std::size_t train = 0;
    for (const auto v : samples.split) train += v == 0;
    std::printf("wrote %s: %zu graph samples (%zu train, %zu test), L %d, T %lld us, N_max %d\n", a->out.c_str(), samples.size(), train,
                samples.size() - train, samples.L, static_cast<long long>(samples.T_us), samples.N_max);
    return 0;
  };
}

}  // namespace evd::app
