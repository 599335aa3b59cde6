// evdenoise: event-camera denoising from the command line.
#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "app/program.hpp"

int main(int argc, char** argv) {
  if (int code = 0; evd::app::run_trainer_if_asked(argc, argv, code)) return code;

  CLI::App app{"evdenoise: removes noise from event-camera streams", "evdenoise"};
  app.require_subcommand(1);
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
  // Listed for --help only: run_trainer_if_asked() hands `train` to evdenoise-train before parsing.
  app.add_subcommand("train", "train the GNN-Transformer on a graph-sample file: runs evdenoise-train (libtorch) from this program's folder")
      ->allow_extras();

  return evd::app::run_program(app, argc, argv, [&] {
    for (auto& [command, run] : commands)
      if (command->parsed()) return run();
    return 0;
  });
}
