// `evdenoise dataset build OUT.h5 SCENE[@TAG]...`: balanced graph samples from labelled
// streams, the paper's way (per scene, as many real as noise events; an 80/20 split by seed),
// into the file the trainer and evaluator read (io/graph_dataset.hpp).
#include <cctype>
#include <cstdio>
#include <fstream>

#include "app/command_homes.hpp"
#include "app/commands.hpp"
#include "app/reader_flags.hpp"
#include "io/graph_dataset.hpp"
#include <evdenoise/reader.hpp>
#include "stages/graph_sampling.hpp"

namespace evd::app {

namespace {

// The hot pixels `evdenoise inject` listed beside a scene (x,y,... per line after a header), as
// x << 16 | y; none when the scene has no list.
std::vector<std::uint32_t> read_hot_list(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::uint32_t> out;
  std::string line;
  for (int number = 1; in && std::getline(in, line); ++number) {
    if (line.empty() || !std::isdigit(static_cast<unsigned char>(line[0]))) continue;
    unsigned x = 0, y = 0;
    if (std::sscanf(line.c_str(), "%u,%u", &x, &y) != 2 || x > 0xffff || y > 0xffff)
      throw CLI::ValidationError("SCENES", path + " line " + std::to_string(number) + ": '" + line + "' is not x,y");
    out.push_back(x << 16 | y);
  }
  return out;
}

}  // namespace

Runner add_dataset_command(CLI::App& app) {
  auto* dataset = app.add_subcommand("dataset", std::string(summary_of("dataset")));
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
    std::int64_t activity_floor_us = 0;
    double hot_share = 0;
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
  cmd->add_option("--hot-share", a->hot_share,
                  "of each scene's noise samples, this share from hot-pixel events where SCENE.hot.csv (from `evdenoise inject`) lists hot pixels")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--activity-bin-us", a->activity_bin_us, "pixel activity: events of a pixel and its neighbours counted over two bins of this length")
      ->check(CLI::Range(std::int64_t{1}, std::int64_t{1} << 40))
      ->capture_default_str();
  cmd->add_option("--activity-floor-us", a->activity_floor_us,
                  "pixel activity: > 0 scales the counts to the full window from the time it covered, at least this; 0: raw counts")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{1} << 40))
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
      std::vector<std::uint8_t> labels, at_hot;
      const std::vector<std::uint32_t> hot = a->hot_share > 0 ? read_hot_list(path + ".hot.csv") : std::vector<std::uint32_t>{};
      {
        auto reader = open_reader(path, a->reader.options());
        std::vector<std::uint8_t> is_hot;
        if (!hot.empty()) {
          const Geometry& g = reader->geometry();
          is_hot.assign(static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height), 0);
          for (const std::uint32_t packed : hot) {
            const int x = static_cast<int>(packed >> 16), y = static_cast<int>(packed & 0xffff);
            if (!g.contains(x, y)) throw CLI::ValidationError("SCENES", path + ".hot.csv lists a pixel outside " + g.to_string());
            is_hot[static_cast<std::size_t>(y) * static_cast<std::size_t>(g.width) + static_cast<std::size_t>(x)] = 1;
          }
        }
        EventChunk chunk;
        while (reader->read(chunk)) {
          if (!chunk.empty() && !chunk.has_labels()) throw CLI::ValidationError("SCENES", path + " has no labels");
          labels.insert(labels.end(), chunk.labels.begin(), chunk.labels.end());
          if (!is_hot.empty())
            for (const Event& e : chunk.events)
              at_hot.push_back(is_hot[static_cast<std::size_t>(e.y) * static_cast<std::size_t>(reader->geometry().width) + static_cast<std::size_t>(e.x)]);
        }
      }
      const std::uint64_t scene_seed = a->seed * 1000003 + s;
      const auto chosen = at_hot.empty() ? choose_balanced(labels, a->per_class, scene_seed) : choose_balanced(labels, a->per_class, scene_seed, at_hot, a->hot_share);
      if (chosen.size() < 2 * a->per_class)
        std::fprintf(stderr, "warning: %s has only %zu events of its smaller class; took as many of each\n", path.c_str(), chosen.size() / 2);
      auto reader = open_reader(path, a->reader.options());
      append_graph_samples(*reader, chosen, a->window, static_cast<std::uint16_t>(s), a->train, scene_seed, samples, a->noise,
                           a->support.radius > 0 ? a->support : SupportCountParams{}, a->activity_bin_us,
                           a->activity_floor_us);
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
