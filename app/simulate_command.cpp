// `evdenoise simulate OUT`: a labelled stream from the DVS simulator, with its APS frames as PNG
// files beside it (OUT.frames/, listed with their times in OUT.frames/index.csv).
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "app/command_homes.hpp"
#include "app/commands.hpp"
#include "app/progress.hpp"
#include "io/picture.hpp"
#include <evdenoise/reader.hpp>
#include <evdenoise/summary.hpp>
#include <evdenoise/writer.hpp>
#include "stages/dvs_simulator.hpp"

namespace evd::app {

Runner add_simulate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", std::string(summary_of("simulate")));
  struct Args {
    std::string out, geometry = "346x260", motion = "square", texture;
    SimulatorConfig sim;
    bool frames = true;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("OUT", a->out, "output event file that keeps labels (.h5, .txt, .csv, .aedat, .mat)")->required();
  cmd->add_option("--light", a->sim.lux, "illumination in lux: 750 office, 300, 5 dusk, 0.15 moonlight (0.1 to 1000)")->capture_default_str();
  cmd->add_option("--motion", a->motion, "static, or square: right, down, left, up")->check(CLI::IsMember({"static", "square"}))->capture_default_str();
  cmd->add_option("--speed", a->sim.speed_px_per_s, "camera speed, pixels per second")->capture_default_str();
  cmd->add_option("--side", a->sim.square_side_px, "side of the square, pixels")->capture_default_str();
  cmd->add_option("--clutter", a->sim.clutter, "procedural scene: shapes relative to one per 2,500 pixels (0.3 sparse, 3 cluttered)")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--duration", a->sim.duration_s, "seconds")->capture_default_str();
  cmd->add_option("--geometry", a->geometry, "sensor size WxH")->capture_default_str();
  cmd->add_option("--texture", a->texture, "scene: an AEDAT 4.0 recording (its first APS frame) or nothing for procedural shapes");
  cmd->add_option("--frame-rate", a->sim.frame_rate_hz, "APS frames per second (0: none)")->capture_default_str();
  cmd->add_option("--seed", a->sim.seed, "random seed: the same seed gives the same output")->capture_default_str();
  return [a]() {
    a->sim.geometry = parse_geometry(a->geometry);
    a->sim.motion = a->motion == "static" ? Motion::static_camera : Motion::square;
    require_label_format(a->out);
    Texture texture;
    if (!a->texture.empty()) {
      ApsFrame first;
      const std::size_t n = for_each_aps_frame(a->texture, [&](const ApsFrame& f) {
        if (first.width == 0) first = f;
      });
      if (n == 0) throw CLI::ValidationError("--texture", a->texture + " holds no APS frames to use as a texture");
      texture = texture_from_frame(first);
      // The camera moves over the frame: the sensor sees a window of it.
      const int side = static_cast<int>(a->sim.square_side_px) + 2;
      a->sim.geometry = {std::min(a->sim.geometry.width, texture.width - side), std::min(a->sim.geometry.height, texture.height - side)};
    }
    DvsSimulator sim(a->sim, std::move(texture));
    WriterOptions wo;
    wo.geometry = a->sim.geometry;
    auto writer = open_writer(a->out, wo);
    const std::filesystem::path frame_dir = a->out + ".frames";
    std::ofstream index;
    if (a->sim.frame_rate_hz > 0) {
      std::filesystem::create_directories(frame_dir);
      index.open(frame_dir / "index.csv");
      index << "t_us,file\n";
    }
    Progress progress("simulating", static_cast<std::uint64_t>(a->sim.duration_s * 1e6));
    StreamSummary summary;
    EventChunk chunk;
    std::vector<ApsFrame> frames;
    std::size_t frame_count = 0;
    while (sim.next(chunk, frames)) {
      summary.add(chunk);
      writer->write(chunk);
      for (const ApsFrame& f : frames) {
        RgbImage image(f.width, f.height);
        for (std::size_t i = 0; i < f.pixels.size(); ++i) image.rgb[3 * i] = image.rgb[3 * i + 1] = image.rgb[3 * i + 2] = f.pixels[i];
        char name[32];
        std::snprintf(name, sizeof name, "%06zu.png", frame_count++);
        write_png((frame_dir / name).string(), image);
        index << f.t << "," << name << "\n";
      }
      frames.clear();
      if (!chunk.empty()) progress.update(static_cast<std::uint64_t>(chunk.events.back().t), writer->events_written());
    }
    writer->close();
    progress.finish();
    const LightLevel& l = sim.light();
    std::printf("simulated %s: %.2f s at %.2f lux (%s), %s: %llu events, %llu real, %llu noise (%.1f%%); %zu APS frames in %s\n",
                a->out.c_str(), a->sim.duration_s, l.lux, a->motion.c_str(), a->sim.geometry.to_string().c_str(),
                static_cast<unsigned long long>(summary.events), static_cast<unsigned long long>(summary.label_real),
                static_cast<unsigned long long>(summary.labelled - summary.label_real),
                summary.labelled ? 100.0 * static_cast<double>(summary.labelled - summary.label_real) / static_cast<double>(summary.labelled) : 0.0,
                frame_count, frame_dir.string().c_str());
    std::printf("  light model: shot noise %.2f Hz/pixel (dark pixels), leak %.2f Hz/pixel, photoreceptor %.0f Hz, jitter %.0f us\n",
                l.shot_rate_hz, l.leak_rate_hz, l.cutoff_hz, l.jitter_us);
    return 0;
  };
}

}  // namespace evd::app
