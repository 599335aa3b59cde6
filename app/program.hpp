// What the two programs (`evdenoise` and the trainer, `evdenoise-train`) share around their
// commands: logging to stderr, `-v`, and errors turned into exit codes (2 for bad input files and
// models, 1 otherwise) with the message on stderr.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace evd::app {

// Parses argv into `app` (named: its name is the logger's), whose commands are already registered, then calls `run` (which runs
// the chosen command) and returns the exit code.
int run_program(CLI::App& app, int argc, char** argv, const std::function<int()>& run);

}  // namespace evd::app
