// Which copy of the forward pass runs: the widest instruction set both built and on this CPU.
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "model/forward_pass.hpp"

namespace evd::forward {

std::vector<InstructionSet> instruction_sets() {
  __builtin_cpu_init();
  std::vector<InstructionSet> sets;
#ifdef EVD_FORWARD_AVX512
  // The copies are compiled for the x86-64 levels: v4 (AVX-512 F, BW, CD, DQ, VL) and v3 (AVX2, FMA).
  sets.push_back({"avx512", forward_avx512::score, __builtin_cpu_supports("x86-64-v4") != 0});
#endif
#ifdef EVD_FORWARD_AVX2
  sets.push_back({"avx2", forward_avx2::score, __builtin_cpu_supports("x86-64-v3") != 0});
#endif
  sets.push_back({"baseline", forward_baseline::score, true});
  return sets;
}

namespace {
InstructionSet choose() {
  const std::vector<InstructionSet> sets = instruction_sets();
  const char* asked = std::getenv("EVDENOISE_ISA");
  if (asked == nullptr || *asked == '\0') {
    for (const InstructionSet& set : sets)
      if (set.runs_here) return set;
  }
  std::string built;
  for (const InstructionSet& set : sets) {
    if (set.name == asked) {
      if (!set.runs_here) throw std::runtime_error("EVDENOISE_ISA=" + std::string(asked) + ": this CPU does not have those instructions");
      return set;
    }
    built += (built.empty() ? "" : ", ") + std::string(set.name);
  }
  throw std::runtime_error("EVDENOISE_ISA=" + std::string(asked) + " is not one this build has: " + built);
}
}  // namespace

const InstructionSet& chosen_instruction_set() {
  static const InstructionSet chosen = choose();
  return chosen;
}

}  // namespace evd::forward
