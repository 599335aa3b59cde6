// `evdenoise model init`: a randomly initialised model file, for tests and benchmarks until a
// trained one exists; `evdenoise model info`: what a model file holds.
#include <cstdio>

#include "app/commands.hpp"
#include "model/gnn_transformer.hpp"

namespace evd::app {

Runner add_model_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("model", "create or inspect model files");
  cmd->require_subcommand(1);
  auto* init = cmd->add_subcommand("init", "write a randomly initialised model (safetensors)");
  auto* info = cmd->add_subcommand("info", "print a model file's architecture and window");
  struct Args {
    ModelSpec spec;
    std::uint64_t seed = 1;
    std::string out, in;
  };
  auto a = std::make_shared<Args>();
  init->add_option("--quantities", a->spec.quantities, "EventConv quantities: 3, 4, 6 or 7")->check(CLI::IsMember({3, 4, 6, 7}))->capture_default_str();
  init->add_option("--layers", a->spec.layers, "encoder and decoder layers, 0..3 (Cases I-IV)")->check(CLI::Range(0, 3))->capture_default_str();
  init->add_flag("--polarity", a->spec.polarity, "one more quantity: whether a node has the event's polarity (beyond the paper)");
  init->add_option("--L", a->spec.L, "volume half-width, pixels")->capture_default_str();
  init->add_option("--T-us", a->spec.T_us, "volume depth, microseconds")->capture_default_str();
  init->add_option("--N-max", a->spec.N_max, "nodes per graph")->capture_default_str();
  init->add_option("--seed", a->seed, "random seed")->capture_default_str();
  init->add_option("OUT", a->out, "output .safetensors")->required();
  info->add_option("MODEL", a->in, "model .safetensors")->required();
  return [a, init]() {
    if (init->parsed()) {
      const GnnTransformer m = GnnTransformer::random(a->spec, a->seed);
      m.save(a->out);
      std::printf("wrote %s: %s, L %d, T %lld us, N_max %d, random (seed %llu)\n", a->out.c_str(), a->spec.name().c_str(), a->spec.L, static_cast<long long>(a->spec.T_us), a->spec.N_max, static_cast<unsigned long long>(a->seed));
      return 0;
    }
    const GnnTransformer m = GnnTransformer::load(a->in);
    const ModelSpec& s = m.spec();
    std::printf("%s: %s, L %d, T %lld us, N_max %d, threshold %.3f\n", a->in.c_str(), s.name().c_str(), s.L,
                static_cast<long long>(s.T_us), s.N_max, s.threshold);
    for (const auto& [k, v] : s.extra_metadata) std::printf("  %s: %s\n", k.c_str(), v.c_str());
    return 0;
  };
}

}  // namespace evd::app
