// evdenoise-lab: the commands that make and score labelled data (render, simulate, label, dataset,
// eval, model) and measure the pipeline (bench), with the lab's libraries (OpenCV, cairo, HDF5 graph files). Users run them as
// `evdenoise COMMAND ...`, which hands them to this program.
#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "app/program.hpp"

int main(int argc, char** argv) {
  CLI::App app{"evdenoise (lab commands, run by evdenoise): makes and scores labelled event data", "evdenoise"};
  return evd::app::run_commands(app, argc, argv,
                                {evd::app::add_render_command, evd::app::add_simulate_command, evd::app::add_label_command,
                                 evd::app::add_dataset_command, evd::app::add_eval_command, evd::app::add_model_command,
                                 evd::app::add_bench_command});
}
