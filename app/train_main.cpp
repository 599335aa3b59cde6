// evdenoise-train: the trainer, a program of its own so that `evdenoise` does not load libtorch
// (about 250 shared libraries and half a second) for every command; `evdenoise train ...` runs it.
#include "app/commands.hpp"
#include "app/program.hpp"

int main(int argc, char** argv) {
  CLI::App app{"evdenoise-train (also run as `evdenoise train`): trains the GNN-Transformer on a graph-sample file with libtorch", "evdenoise-train"};
  const evd::app::Runner run = evd::app::add_train_options(app);
  return evd::app::run_program(app, argc, argv, run);
}
