// `evdenoise inject IN OUT`: noise of known rate merged into a recording, labelled (recorded
// events 1, injected ones 0), streaming. With hot pixels, their places go beside OUT in
// OUT.hot.csv (x,y,rate_hz,polarity), which `evdenoise eval --hot-pixels` reads.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <spdlog/spdlog.h>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/reader_flags.hpp"
#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include "stages/noise_injection.hpp"

namespace evd::app {

Runner add_inject_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("inject", "merge labelled shot, leak and hot-pixel noise of known rate into a recording");
  struct Args {
    std::string in, out;
    NoiseSpec noise;
    std::string noise_from, noise_from_geometry;
    double noise_from_keep = 1.0;
    double time_stretch = 1.0;
    ReaderFlags reader;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input event file")->required();
  cmd->add_option("OUT", a->out, "output file that keeps labels: .txt, .csv, .aedat (DAVIS), .h5 or .mat")->required();
  cmd->add_option("--shot-rate", a->noise.shot_rate_hz, "shot noise, Hz per pixel (sensor average)")->capture_default_str();
  cmd->add_option("--rate-spread", a->noise.rate_spread_decades, "standard deviation of log10 of the per-pixel shot rates")->capture_default_str();
  cmd->add_option("--leak-rate", a->noise.leak_rate_hz, "leak noise, ON events per pixel per second")->capture_default_str();
  cmd->add_option("--leak-jitter", a->noise.leak_jitter, "standard deviation of a leak period, as a fraction of it")->capture_default_str();
  cmd->add_option("--hot-pixels", a->noise.hot_pixels, "number of hot pixels")->capture_default_str();
  cmd->add_option("--hot-rate", a->noise.hot_rate_hz, "events per second of each hot pixel (with --hot-rate-max: the lowest)")->capture_default_str();
  cmd->add_option("--hot-rate-max", a->noise.hot_rate_max_hz, "each hot pixel's rate drawn log-uniformly from --hot-rate to this (0: all at --hot-rate)")
      ->capture_default_str();
  cmd->add_flag("--ignore-input-labels", a->noise.ignore_input_labels,
                "label every recorded event real even when the input has labels (labels that mean something else)");
  cmd->add_flag("--hot-fixed-polarity", a->noise.hot_fixed_polarity, "each hot pixel fires with one polarity of its own, not either");
  cmd->add_option("--noise-from", a->noise_from,
                  "also the events of this noise-only recording (no scene), tiled or cropped to the sensor and looped in time, as noise");
  cmd->add_option("--noise-from-geometry", a->noise_from_geometry, "the noise recording's sensor size WxH, when its file gives none (libcaer records)");
  cmd->add_option("--noise-from-keep", a->noise_from_keep, "the fraction of the recorded noise's events kept (thinned by the seed)")
      ->check(CLI::Range(1e-6, 1.0))
      ->capture_default_str();
  cmd->add_option("--time-stretch", a->time_stretch,
                  "the recording's time from its first event multiplied by this before the noise goes in: > 1 a slower scene (training augmentation)")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--seed", a->noise.seed, "random seed: the same seed gives the same output")->capture_default_str();
  a->reader.add_to(*cmd);
  return [a]() {
    require_label_format(a->out);
    RecordedNoise recorded;
    if (!a->noise_from.empty()) {
      ReaderOptions noise_options;
      if (!a->noise_from_geometry.empty()) noise_options.geometry = parse_geometry(a->noise_from_geometry);
      auto noise_reader = open_reader(a->noise_from, noise_options);
      recorded.geometry = noise_reader->geometry();
      recorded.keep = a->noise_from_keep;
      EventChunk chunk;
      while (noise_reader->read(chunk)) recorded.events.insert(recorded.events.end(), chunk.events.begin(), chunk.events.end());
      if (noise_reader->stats().out_of_geometry)
        spdlog::warn("{}: {} events outside its geometry were left out", a->noise_from, noise_reader->stats().out_of_geometry);
    }
    auto reader = open_reader(a->in, a->reader.options());
    NoiseInjector injector(reader->geometry(), a->noise, std::move(recorded));
    WriterOptions wo;
    wo.geometry = reader->geometry();
    auto writer = open_writer(a->out, wo);
    Progress progress("injecting", reader->file_size());
    EventChunk chunk, merged;
    std::int64_t first = 0, last = 0;
    int status = 0;
    try {
      while (reader->read(chunk)) {
        if (chunk.empty()) continue;
        if (injector.counts().recorded == 0) first = chunk.events.front().t;
        if (a->time_stretch != 1.0)  // about the first event, which stays where it was
          for (Event& e : chunk.events) e.t = first + static_cast<std::int64_t>(std::llround(static_cast<double>(e.t - first) * a->time_stretch));
        last = chunk.events.back().t;
        injector.inject(chunk, merged);
        writer->write(merged);
        progress.update(reader->bytes_read(), writer->events_written());
      }
    } catch (const FormatError& e) {
      progress.finish();
      spdlog::error("{}", e.what());
      spdlog::error("the output holds the events before the fault, with their noise");
      status = 2;
    }
    writer->close();
    progress.finish();
    const NoiseCounts& c = injector.counts();
    const double seconds = static_cast<double>(last - first) * 1e-6;
    const double pixels = static_cast<double>(reader->geometry().width) * reader->geometry().height;
    const double per_pixel = seconds > 0 ? 1.0 / (seconds * pixels) : 0.0;
    std::printf("%s -> %s: %llu recorded events (label 1) over %.3f s, %llu injected (label 0)\n", a->in.c_str(), a->out.c_str(),
                static_cast<unsigned long long>(c.recorded), seconds, static_cast<unsigned long long>(c.injected()));
    std::printf("  shot  %llu ON + %llu OFF = %.3f Hz/pixel (asked %.3f)\n", static_cast<unsigned long long>(c.shot_on),
                static_cast<unsigned long long>(c.shot_off), static_cast<double>(c.shot_on + c.shot_off) * per_pixel, a->noise.shot_rate_hz);
    std::printf("  leak  %llu = %.3f Hz/pixel (asked %.3f)\n", static_cast<unsigned long long>(c.leak),
                static_cast<double>(c.leak) * per_pixel, a->noise.leak_rate_hz);
    std::printf("  hot   %llu from %d pixels = %.1f Hz each (asked %.1f%s)\n", static_cast<unsigned long long>(c.hot), a->noise.hot_pixels,
                a->noise.hot_pixels > 0 && seconds > 0 ? static_cast<double>(c.hot) / seconds / a->noise.hot_pixels : 0.0,
                a->noise.hot_rate_hz, a->noise.hot_rate_max_hz > a->noise.hot_rate_hz ? (" to " + std::to_string(a->noise.hot_rate_max_hz)).c_str() : "");
    if (!a->noise_from.empty())
      std::printf("  recorded noise  %llu from %s = %.3f Hz/pixel\n", static_cast<unsigned long long>(c.transplanted), a->noise_from.c_str(),
                  static_cast<double>(c.transplanted) * per_pixel);
    if (!injector.hot_pixels().empty()) {
      const std::string hot_path = a->out + ".hot.csv";
      std::ofstream hot(hot_path);
      hot << "x,y,rate_hz,polarity\n";
      const int width = reader->geometry().width;
      for (std::size_t i = 0; i < injector.hot_pixels().size(); ++i) {
        const std::uint32_t p = injector.hot_pixels()[i];
        hot << p % static_cast<std::uint32_t>(width) << ',' << p / static_cast<std::uint32_t>(width) << ',' << injector.hot_rate_hz(i) << ','
            << (injector.hot_polarity(i) < 0 ? "either" : injector.hot_polarity(i) ? "on" : "off") << '\n';
      }
      if (!hot) throw FormatError(hot_path, 0, "cannot write the hot pixels' list");
      std::printf("  hot pixels listed in %s\n", hot_path.c_str());
    }
    return status;
  };
}

}  // namespace evd::app
