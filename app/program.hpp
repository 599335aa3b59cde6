// What the two programs (`evdenoise` and the trainer, `evdenoise-train`) share around their
// commands: logging to stderr, `-v`, and errors turned into exit codes (2 for bad input files and
// models, 1 otherwise) with the message on stderr.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <initializer_list>

#include "app/commands.hpp"

namespace evd::app {

// Parses argv into `app` (named: its name is the logger's), whose commands are already registered, then calls `run` (which runs
// the chosen command) and returns the exit code.
int run_program(CLI::App& app, int argc, char** argv, const std::function<int()>& run);

// A program of subcommands: registers each of `commands` on `app`, then `after_adding` (more
// subcommands, for instance), requires exactly one and runs the chosen one through run_program().
int run_commands(CLI::App& app, int argc, char** argv, std::initializer_list<Runner (*)(CLI::App&)> commands,
                 const std::function<void()>& after_adding = {});

}  // namespace evd::app
