// `evdenoise info FILE`: what a recording holds.
#include <cstdio>
#include <spdlog/spdlog.h>

#include "app/commands.hpp"
#include "app/progress.hpp"
#include "app/reader_flags.hpp"
#include <evdenoise/reader.hpp>
#include <evdenoise/summary.hpp>

namespace evd::app {
namespace {

void print_summary(const EventReader& reader, const StreamSummary& s) {
  std::printf("file            %s\n", reader.path().c_str());
  std::printf("format          %s\n", std::string(format_name(reader.format())).c_str());
  if (reader.geometry_given())
    std::printf("geometry        %s\n", reader.geometry().to_string().c_str());
  else
    std::printf("geometry        unknown: the file gives none (the x and y ranges below are what its events use; pass --geometry WxH to the commands that need one)\n");
  std::printf("events          %llu\n", static_cast<unsigned long long>(s.events));
  if (s.events) {
    std::printf("time            %lld -> %lld us\n", static_cast<long long>(s.first_t), static_cast<long long>(s.last_t));
    std::printf("duration        %.6f s\n", static_cast<double>(s.duration_us()) * 1e-6);
    std::printf("mean rate       %.3f Mev/s\n", s.mean_rate_ev_per_s() * 1e-6);
    std::printf("peak rate       %.3f Mev/s (busiest %lld ms window)\n", s.peak_rate_ev_per_s() * 1e-6,
                static_cast<long long>(s.peak_window_us / 1000));
    std::printf("x range         %d..%d\n", s.min_x, s.max_x);
    std::printf("y range         %d..%d\n", s.min_y, s.max_y);
    std::printf("polarity        ON %llu / OFF %llu (%.1f%% ON)\n", static_cast<unsigned long long>(s.on),
                static_cast<unsigned long long>(s.off()), 100.0 * static_cast<double>(s.on) / static_cast<double>(s.events));
  }
  if (reader.has_labels())
    std::printf("labels          real %llu / noise %llu\n", static_cast<unsigned long long>(s.label_real),
                static_cast<unsigned long long>(s.labelled - s.label_real));
  for (const auto& stream : reader.streams())
    std::printf("stream          %d %s '%s' %s %s\n", stream.id, stream.type.c_str(), stream.name.c_str(),
                stream.geometry.to_string().c_str(), stream.source.c_str());
  const ReadStats& st = reader.stats();
  if (reader.geometry_given() || st.out_of_geometry > 0) std::printf("out of geometry %llu\n", static_cast<unsigned long long>(st.out_of_geometry));
  std::printf("backwards steps %llu (largest %lld us, dropped %llu)\n", static_cast<unsigned long long>(st.backwards_steps),
              static_cast<long long>(st.largest_backwards_step_us), static_cast<unsigned long long>(st.dropped_backwards));
  std::printf("counter wraps   %llu\n", static_cast<unsigned long long>(st.wraps));
  for (const auto& [kind, count] : st.skipped)
    std::printf("skipped         %llu %s\n", static_cast<unsigned long long>(count), kind.c_str());
}

}  // namespace

Runner add_info_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "what a recording holds: format, geometry, counts, rates, streams");
  auto path = std::make_shared<std::string>();
  auto flags = std::make_shared<ReaderFlags>();
  cmd->add_option("FILE", *path, "event file")->required();
  flags->add_to(*cmd);
  return [path, flags]() {
    ReaderOptions options = flags->options();
    options.geometry_optional = true;  // a file without one is described, not refused
    auto reader = open_reader(*path, options);
    StreamSummary summary;
    Progress progress("reading", reader->file_size());
    EventChunk chunk;
    int status = 0;
    try {
      while (reader->read(chunk)) {
        summary.add(chunk);
        progress.update(reader->bytes_read(), summary.events);
      }
    } catch (const FormatError& e) {
      progress.finish();
      spdlog::error("{}", e.what());
      spdlog::error("the summary below covers the {} events before the fault", summary.events);
      status = 2;
    }
    progress.finish();
    print_summary(*reader, summary);
    return status;
  };
}

}  // namespace evd::app
