// `evdenoise train ...`: the trainer is its own program (app/train_main.cpp), so that every other
// command starts without loading libtorch.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "app/commands.hpp"

namespace evd::app {

bool run_trainer_if_asked(int argc, char** argv, int& exit_code) {
  int at = 1;
  while (at < argc && argv[at][0] == '-') ++at;  // global flags (-v) before the command
  if (at >= argc || std::string_view(argv[at]) != "train") return false;
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  const fs::path trainer = (error ? fs::path(argv[0]) : self).parent_path() / "evdenoise-train";
  std::string name = trainer.string();
  std::vector<char*> args{name.data()};
  for (int i = 1; i < argc; ++i)
    if (i != at) args.push_back(argv[i]);
  args.push_back(nullptr);
  ::execv(name.c_str(), args.data());
  if (errno == ENOENT)
    std::fprintf(stderr, "[error] evdenoise train: %s does not exist: the trainer is built only where libtorch is found (Debian's libtorch-dev)\n", name.c_str());
  else
    std::fprintf(stderr, "[error] evdenoise train: cannot run %s: %s\n", name.c_str(), std::strerror(errno));
  exit_code = 1;
  return true;
}

}  // namespace evd::app
