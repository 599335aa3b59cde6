// `evdenoise inject IN OUT`: noise of known rate merged into a recording, labelled (recorded
// events 1, injected ones 0), streaming.
#include <cstdio>
#include <spdlog/spdlog.h>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/reader_flags.hpp"
#include "io/reader.hpp"
#include "io/writer.hpp"
#include "stages/noise_injection.hpp"

namespace evd::app {

Runner add_inject_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("inject", "merge labelled shot, leak and hot-pixel noise of known rate into a recording");
  struct Args {
    std::string in, out;
    NoiseSpec noise;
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
  cmd->add_option("--hot-rate", a->noise.hot_rate_hz, "events per second of each hot pixel")->capture_default_str();
  cmd->add_option("--seed", a->noise.seed, "random seed: the same seed gives the same output")->capture_default_str();
  a->reader.add_to(*cmd);
  return [a]() {
    require_label_format(a->out);
    auto reader = open_reader(a->in, a->reader.options());
    NoiseInjector injector(reader->geometry(), a->noise);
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
    std::printf("  hot   %llu from %d pixels = %.1f Hz each (asked %.1f)\n", static_cast<unsigned long long>(c.hot), a->noise.hot_pixels,
                a->noise.hot_pixels > 0 && seconds > 0 ? static_cast<double>(c.hot) / seconds / a->noise.hot_pixels : 0.0,
                a->noise.hot_rate_hz);
    return status;
  };
}

}  // namespace evd::app
