// The command-line options that say how to read an input file, shared by every subcommand.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include <evdenoise/reader.hpp>

namespace evd::app {

struct ReaderFlags {
  std::string format;
  std::string geometry;
  std::string time_unit = "auto";
  std::string bit10 = "special";
  int index_base = 0;
  std::string stream;
  std::string backwards = "clamp";
  bool reconnect = false;

  void add_to(CLI::App& command);
  // Throws CLI::ValidationError on values that do not parse.
  ReaderOptions options() const;
};

// The format a --to option names; CLI::ValidationError for one that cannot be written.
Format parse_output_format(const std::string& name);

}  // namespace evd::app
