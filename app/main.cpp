// evdenoise: event-camera denoising from the command line.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "app/commands.hpp"
#include "io/error.hpp"
#include "model/safetensors.hpp"

int main(int argc, char** argv) {
  auto logger = spdlog::stderr_color_mt("evdenoise");
  spdlog::set_default_logger(logger);
  spdlog::set_pattern("[%l] %v");

  CLI::App app{"evdenoise: removes noise from event-camera streams"};
  app.require_subcommand(1);
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "log decisions such as detected units");
  std::vector<std::pair<CLI::App*, evd::app::Runner>> commands;
  const auto add = [&](evd::app::Runner (*adder)(CLI::App&)) {
    const std::size_t before = app.get_subcommands({}).size();
    evd::app::Runner run = adder(app);
    commands.emplace_back(app.get_subcommands({}).at(before), std::move(run));
  };
  add(evd::app::add_info_command);
  add(evd::app::add_convert_command);
  add(evd::app::add_generate_command);
  add(evd::app::add_model_command);
  add(evd::app::add_filter_command);
  add(evd::app::add_bench_command);
  add(evd::app::add_inject_command);
  add(evd::app::add_render_command);
  add(evd::app::add_simulate_command);
  add(evd::app::add_label_command);
  add(evd::app::add_dataset_command);
  add(evd::app::add_eval_command);
#ifdef EVD_HAVE_TORCH
  add(evd::app::add_train_command);
#endif

  CLI11_PARSE(app, argc, argv);
  if (verbose) spdlog::set_level(spdlog::level::debug);
  try {
    for (auto& [command, run] : commands)
      if (command->parsed()) return run();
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
  return 0;
}
