// evdenoise: event-camera denoising from the command line. This front program holds the commands
// that need only the library; the lab's and the trainer's run as programs of their own beside it
// (app/command_homes.hpp), so that it starts without loading OpenCV, cairo or libtorch.
#include <CLI/CLI.hpp>

#include "app/command_homes.hpp"
#include "app/commands.hpp"
#include "app/program.hpp"

int main(int argc, char** argv) {
  if (int code = 0; evd::app::run_elsewhere_if_asked(argc, argv, code)) return code;

  CLI::App app{"evdenoise: removes noise from event-camera streams", "evdenoise"};
  return evd::app::run_commands(app, argc, argv,
                                {evd::app::add_info_command, evd::app::add_convert_command, evd::app::add_generate_command,
                                 evd::app::add_filter_command, evd::app::add_inject_command},
                                [&] {
                                  // Listed for --help only: run_elsewhere_if_asked() has handed these to their programs.
                                  for (const evd::app::CommandHome& home : evd::app::commands_elsewhere())
                                    app.add_subcommand(std::string(home.command), std::string(home.summary) + " (runs " + std::string(home.program) + ")")
                                        ->allow_extras();
                                });
}
