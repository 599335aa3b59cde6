// `evdenoise generate OUT`: a labelled synthetic stream that needs no input file.
#include <cstdio>

#include "app/commands.hpp"
#include <evdenoise/summary.hpp>
#include <evdenoise/writer.hpp>
#include "stages/synthetic_scene.hpp"

namespace evd::app {

Runner add_generate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("generate", "write a labelled synthetic stream (a sweeping bar under shot noise)");
  struct Args {
    std::string out, geometry = "346x260";
    SyntheticSceneConfig scene;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("OUT", a->out, "output file; its extension picks the format")->required();
  cmd->add_option("--geometry", a->geometry, "sensor size WxH")->capture_default_str();
  cmd->add_option("--duration", a->scene.duration_s, "seconds")->capture_default_str();
  cmd->add_option("--noise-rate", a->scene.shot_noise_hz_per_pixel, "shot noise, Hz per pixel")->capture_default_str();
  cmd->add_option("--speed", a->scene.bar_speed_px_per_s, "bar speed, pixels per second")->capture_default_str();
  cmd->add_option("--seed", a->scene.seed, "random seed")->capture_default_str();
  return [a]() {
    a->scene.geometry = parse_geometry(a->geometry);
    SyntheticScene scene(a->scene);
    WriterOptions wo;
    wo.geometry = a->scene.geometry;
    auto writer = open_writer(a->out, wo);
    StreamSummary summary;
    EventChunk chunk;
    while (scene.next(chunk)) {
      summary.add(chunk);
      writer->write(chunk);
    }
    writer->close();
    std::printf("generated %s: %llu events over %.3f s on %s (%llu real, %llu noise)\n", a->out.c_str(),
                static_cast<unsigned long long>(summary.events), a->scene.duration_s, a->geometry.c_str(),
                static_cast<unsigned long long>(summary.label_real),
                static_cast<unsigned long long>(summary.labelled - summary.label_real));
    return 0;
  };
}

}  // namespace evd::app
