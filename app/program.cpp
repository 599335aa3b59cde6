#include "app/program.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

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

}  // namespace evd::app
