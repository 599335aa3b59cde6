// `evdenoise convert IN OUT`: any readable format to any writable one.
#include <cstdio>
#include <spdlog/spdlog.h>

#include "app/commands.hpp"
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
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("IN", a->in, "input event file")->required();
  cmd->add_option("OUT", a->out, "output file; its extension picks the format")->required();
  cmd->add_option("--to", a->out_format, "output format (text, csv, aedat2, aedat4, evt2, dat, hdf5, mat)");
  cmd->add_option("--compression", a->compression, "AEDAT 4.0 packets: none, lz4, lz4-high, zstd, zstd-high")
      ->check(CLI::IsMember({"none", "lz4", "lz4-high", "zstd", "zstd-high"}));
  a->flags.add_to(*cmd);
  return [a]() {
    auto reader = open_reader(a->in, a->flags.options());
    WriterOptions wo;
    if (!a->out_format.empty()) {
      const auto f = parse_format(a->out_format);
      if (!f || !can_write(*f)) throw CLI::ValidationError("--to", "cannot write format '" + a->out_format + "'");
      wo.format = *f;
    }
    wo.geometry = reader->geometry();
    const std::string& c = a->compression;
    wo.aedat4_compression = c == "none" ? Aedat4Compression::none : c == "lz4-high" ? Aedat4Compression::lz4_high
                            : c == "zstd" ? Aedat4Compression::zstd : c == "zstd-high" ? Aedat4Compression::zstd_high
                                          : Aedat4Compression::lz4;
    auto writer = open_writer(a->out, wo);
    Progress progress("converting", reader->file_size());
    EventChunk chunk;
    int status = 0;
    try {
      while (reader->read(chunk)) {
        writer->write(chunk);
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
    std::printf("%s (%s) -> %s: %llu events%s, %llu out of geometry, %llu backwards steps\n", a->in.c_str(),
                std::string(format_name(reader->format())).c_str(), a->out.c_str(),
                static_cast<unsigned long long>(writer->events_written()), reader->has_labels() ? " with labels" : "",
                static_cast<unsigned long long>(reader->stats().out_of_geometry),
                static_cast<unsigned long long>(reader->stats().backwards_steps));
    return status;
  };
}

}  // namespace evd::app
