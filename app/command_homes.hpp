// Which program runs a command of `evdenoise`. The front program holds the commands that need only
// the library, so that it starts in milliseconds; the lab's commands (OpenCV, cairo, graph-sample
// files) live in evdenoise-lab and training (libtorch) in evdenoise-train, each beside it.
#pragma once

#include <span>
#include <string_view>

namespace evd::app {

struct CommandHome {
  std::string_view command;
  std::string_view program;  // in the front program's folder
  bool program_takes_command;  // false: the program is the command (`evdenoise-train OPTIONS`)
  std::string_view summary;  // for both programs' --help
  std::string_view when_missing;  // said when the program is not there
};

std::span<const CommandHome> commands_elsewhere();
// The summary of a command in commands_elsewhere(); throws std::logic_error for any other.
std::string_view summary_of(std::string_view command);

// When argv (`evdenoise [-v...] COMMAND ...`) names a command of another program, that program
// replaces this process with the same arguments; if it cannot, returns true with `exit_code` set
// after saying why. Returns false for the front program's own commands.
bool run_elsewhere_if_asked(int argc, char** argv, int& exit_code);

}  // namespace evd::app
