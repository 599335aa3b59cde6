// The subcommands of `evdenoise`; each registers itself on the top-level CLI11 app and runs
// when chosen. Every run returns the process exit code.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace evd::app {

using Runner = std::function<int()>;

// Throws CLI::ValidationError naming the output file when its format cannot store labels.
void require_label_format(const std::string& out);

Runner add_info_command(CLI::App& app);
Runner add_convert_command(CLI::App& app);
Runner add_generate_command(CLI::App& app);
Runner add_model_command(CLI::App& app);
Runner add_filter_command(CLI::App& app);
Runner add_bench_command(CLI::App& app);
Runner add_inject_command(CLI::App& app);
Runner add_render_command(CLI::App& app);
Runner add_simulate_command(CLI::App& app);
Runner add_label_command(CLI::App& app);
Runner add_dataset_command(CLI::App& app);
Runner add_eval_command(CLI::App& app);
// The trainer's options, on the app given (the root of `evdenoise-train`, built with libtorch).
Runner add_train_options(CLI::App& app);

}  // namespace evd::app
