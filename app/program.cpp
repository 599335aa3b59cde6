#include "app/program.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <utility>
#include <vector>

#include <evdenoise/error.hpp>
#include "model/safetensors.hpp"

namespace evd::app {

int run_program(CLI::App& app, int argc, char** argv, const std::function<int()>& run) {
  auto logger = spdlog::stderr_color_mt(app.get_name());
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%l] %v");
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log decisions such as detected units");
  CLI11_PARSE(app, argc, argv);
  if (verbose) spdlog::set_level(spdlog::level::debug);
  try {
    return run();
  } catch (const evd::FormatError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const evd::ModelError& e) {
    spdlog::error("{}", e.what());
    return 2;
  } catch (const CLI::Error& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}

int run_commands(CLI::App& app, int argc, char** argv, std::initializer_list<Runner (*)(CLI::App&)> commands,
                 const std::function<void()>& after_adding) {
  app.require_subcommand(1);
  std::vector<std::pair<CLI::App*, Runner>> runners;
  for (Runner (*add)(CLI::App&) : commands) {
    const std::size_t before = app.get_subcommands({}).size();
    Runner run = add(app);
    runners.emplace_back(app.get_subcommands({}).at(before), std::move(run));
  }
  if (after_adding) after_adding();
  return run_program(app, argc, argv, [&] {
    for (auto& [command, run] : runners)
      if (command->parsed()) return run();
    return 0;
  });
}

}  // namespace evd::app
