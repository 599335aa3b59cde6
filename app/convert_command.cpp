// `evdenoise convert IN OUT`: any readable format to any writable one.
#include <cstdio>
#include <spdlog/spdlog.h>

#include "app/commands.hpp"
#include "app/live_flags.hpp"
#include "app/progress.hpp"
#include "app/reader_flags.hpp"
#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>

namespace evd::app {

Runner add_convert_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("convert", "rewrite a recording in another format (labels kept where both can hold them)");
  struct Args {
    std::string in, out, out_format, compression = "lz4";
    ReaderFlags flags;
    LiveFlags live;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input event file, - for standard input, or tcp://HOST:PORT (a DV network stream)")->required();
  cmd->add_option("OUT", a->out, "output file (its extension picks the format), - for standard output, or tcp-listen://HOST:PORT")
      ->required();
  cmd->add_option("--to", a->out_format, "output format (text, csv, aedat2, aedat4, evt2, dat, hdf5, mat)");
  cmd->add_option("--compression", a->compression, "AEDAT 4.0 packets: none, lz4, lz4-high, zstd, zstd-high")
      ->check(CLI::IsMember({"none", "lz4", "lz4-high", "zstd", "zstd-high"}));
  a->flags.add_to(*cmd);
  a->live.add_to(*cmd);
  return [a]() {
    install_stop_handlers();
    ReaderOptions ro = a->flags.options();
    ro.stop = &stop_requested();
    auto reader = open_reader(a->in, ro);
    WriterOptions wo;
    if (!a->out_format.empty()) wo.format = parse_output_format(a->out_format);
    wo.geometry = reader->geometry();
    const std::string& c = a->compression;
    wo.aedat4_compression = c == "none" ? Aedat4Compression::none : c == "lz4-high" ? Aedat4Compression::lz4_high
                            : c == "zstd" ? Aedat4Compression::zstd : c == "zstd-high" ? Aedat4Compression::zstd_high
                                          : Aedat4Compression::lz4;
    a->live.apply(wo, reader->live());
    auto writer = open_writer(a->out, wo);
    const bool live_output = endpoint_of(a->out) != Endpoint::file;
    Pacer pacer(a->live.realtime);
    Progress progress("converting", reader->file_size());
    EventChunk chunk, slice;
    int status = 0;
    try {
      while (!stop_requested() && reader->read(chunk)) {
        const bool labelled = chunk.labels.size() == chunk.events.size();
        std::size_t at = 0;
        pacer.pace(chunk.events, [&](std::span<const Event> events) {
          if (events.size() == chunk.events.size()) {
            writer->write(chunk);
          } else {
            slice.events.assign(events.begin(), events.end());
            slice.labels.clear();
            if (labelled) slice.labels.assign(chunk.labels.begin() + at, chunk.labels.begin() + at + events.size());
            writer->write(slice);
          }
          at += events.size();
          if (live_output) writer->flush();
        });
        progress.update(reader->bytes_read(), writer->events_written());
      }
    } catch (const FormatError& e) {
      progress.finish();
      spdlog::error("{}", e.what());
      spdlog::error("the output holds the {} events before the fault", writer->events_written());
      status = 2;
    }
    writer->close();
    progress.finish();
    if (stop_requested()) spdlog::warn("stopped by a signal: the output holds the {} events read before it", writer->events_written());
    // With the events on standard output, the summary goes to standard error.
    std::fprintf(a->out == "-" ? stderr : stdout, "%s (%s) -> %s: %llu events%s, %llu out of geometry, %llu backwards steps\n", a->in.c_str(),
                std::string(format_name(reader->format())).c_str(), a->out.c_str(),
                static_cast<unsigned long long>(writer->events_written()), reader->has_labels() ? " with labels" : "",
                static_cast<unsigned long long>(reader->stats().out_of_geometry),
                static_cast<unsigned long long>(reader->stats().backwards_steps));
    return status;
  };
}

}  // namespace evd::app
