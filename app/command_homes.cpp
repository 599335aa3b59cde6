#include "app/command_homes.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace evd::app {
namespace {

constexpr std::string_view kLabMissing = "the lab's program is built with evdenoise (cmake --build) and installed beside it";

constexpr CommandHome kHomes[] = {
    {"render", "evdenoise-lab", true, "draw the events of a time window as a PNG", kLabMissing},
    {"simulate", "evdenoise-lab", true, "simulate a DVS recording with exact labels and APS frames", kLabMissing},
    {"label", "evdenoise-lab", true, "label a recording's events real or noise", kLabMissing},
    {"dataset", "evdenoise-lab", true, "graph-sample datasets for training and evaluation", kLabMissing},
    {"eval", "evdenoise-lab", true, "compare the classical filters (and a model) on a labelled recording or a graph-sample file", kLabMissing},
    {"model", "evdenoise-lab", true, "create, inspect and calibrate model files, and set their operating point", kLabMissing},
    // In the lab for its charts (cairo): the latency histograms of paced runs.
    {"bench", "evdenoise-lab", true, "end-to-end throughput and latency of the pipeline, unpaced or paced at a rate", kLabMissing},
    {"train", "evdenoise-train", false, "train the GNN-Transformer on a graph-sample file (libtorch)",
     "the trainer is built only where libtorch is found (Debian's libtorch-dev)"},
};

const CommandHome* find_home(std::string_view command) {
  const auto* home = std::find_if(std::begin(kHomes), std::end(kHomes), [&](const CommandHome& h) { return h.command == command; });
  return home == std::end(kHomes) ? nullptr : home;
}

}  // namespace

std::span<const CommandHome> commands_elsewhere() { return kHomes; }

std::string_view summary_of(std::string_view command) {
  if (const CommandHome* home = find_home(command)) return home->summary;
  throw std::logic_error("no command '" + std::string(command) + "' outside the front program");
}

bool run_elsewhere_if_asked(int argc, char** argv, int& exit_code) {
  int at = 1;
  while (at < argc && argv[at][0] == '-') ++at;  // global flags (-v) before the command
  if (at >= argc) return false;
  const CommandHome* home = find_home(argv[at]);
  if (home == nullptr) return false;
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  std::string name = ((error ? fs::path(argv[0]) : self).parent_path() / home->program).string();
  std::vector<char*> args{name.data()};
  for (int i = 1; i < argc; ++i)
    if (i != at || home->program_takes_command) args.push_back(argv[i]);
  args.push_back(nullptr);
  ::execv(name.c_str(), args.data());
  if (errno == ENOENT)
    std::fprintf(stderr, "[error] evdenoise %s: %s does not exist: %.*s\n", argv[at], name.c_str(), static_cast<int>(home->when_missing.size()),
                 home->when_missing.data());
  else
    std::fprintf(stderr, "[error] evdenoise %s: cannot run %s: %s\n", argv[at], name.c_str(), std::strerror(errno));
  exit_code = 1;
  return true;
}

}  // namespace evd::app
