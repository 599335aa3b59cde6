// The forward pass's copies, one per instruction set: each the CPU runs scores as the others do
// (to float rounding: the levels' exp and rsqrt differ in their last bits), the one chosen is the
// widest, and their objects define nothing outside their own namespaces, so that the linker can
// never hand another copy's (or the rest of the program's) inline code AVX-512 instructions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "model/forward_pass.hpp"
#include "model/gnn_transformer.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

std::vector<GnnTransformer> models() {
  std::vector<GnnTransformer> all{GnnTransformer::load(EVD_SOURCE_DIR "/data/models/default.safetensors")};
  ModelSpec paper;  // 7Q, 2 layers
  all.push_back(GnnTransformer::random(paper, 1));
  ModelSpec wide;
  wide.quantities = 4;
  wide.polarity = true;
  wide.embedding = 16;
  wide.layers = 3;
  all.push_back(GnnTransformer::random(wide, 2));
  ModelSpec bare;
  bare.quantities = 3;
  bare.layers = 0;
  all.push_back(GnnTransformer::random(bare, 3));
  return all;
}

TEST(ForwardPass, EveryInstructionSetThisCpuRunsScoresAsTheBaselineDoes) {
  const auto sets = forward::instruction_sets();
  ASSERT_EQ(sets.back().name, "baseline");
  for (const GnnTransformer& model : models()) {
    const std::size_t windows = model.spec().measures().support.windows();
    const GraphBatch batch = test::random_graph_batch(model.spec().N_max, 300, 9, windows, 24);
    std::vector<float> reference(batch.size);
    sets.back().score(model.weights(), batch, reference.data(), {}, false);
    for (const auto& set : sets) {
      if (!set.runs_here) {
        std::printf("[ NOTE     ] %.*s: not on this CPU\n", static_cast<int>(set.name.size()), set.name.data());
        continue;
      }
      std::vector<float> p(batch.size);
      set.score(model.weights(), batch, p.data(), {}, false);
      for (std::size_t e = 0; e < batch.size; ++e) ASSERT_NEAR(p[e], reference[e], 2e-5f) << set.name << " " << model.spec().name() << " event " << e;
    }
  }
}

TEST(ForwardPass, ScoreRunsTheWidestInstructionSetThisCpuHas) {
  if (std::getenv("EVDENOISE_ISA")) GTEST_SKIP() << "EVDENOISE_ISA chooses";
  for (const auto& set : forward::instruction_sets())
    if (set.runs_here) {
      EXPECT_EQ(forward::chosen_instruction_set().name, set.name);
      break;
    }
}

#ifdef EVD_FORWARD_OBJECTS
TEST(ForwardPass, ItsObjectsDefineNothingOutsideTheirOwnNamespaces) {
  std::stringstream objects(EVD_FORWARD_OBJECTS);
  int checked = 0;
  for (std::string object; std::getline(objects, object, '|');) {
    const auto at = object.find("evdenoise_forward_");
    ASSERT_NE(at, std::string::npos) << object;
    const std::string variant = object.substr(at + 18, object.find('.', at) - at - 18);
    std::string symbols;
    ASSERT_EQ(test::run_command("nm -C --defined-only '" + object + "'", &symbols), 0) << object;
    std::stringstream lines(symbols);
    int global = 0;
    for (std::string line; std::getline(lines, line);) {
      if (line.size() < 20) continue;
      const char type = line[17];
      const std::string name = line.substr(19);
      if (std::islower(static_cast<unsigned char>(type)) && type != 'u' && type != 'v' && type != 'w') continue;  // local
      ++global;
      const bool own = name.find("forward_" + variant) != std::string::npos || name.find("Eigen_" + variant) != std::string::npos;
      const bool shared_data = name == "DW.ref.__gxx_personality_v0";  // the same pointer in every object
      EXPECT_TRUE(own || shared_data) << object << " defines " << type << " " << name;
    }
    EXPECT_GT(global, 0) << object << ": no score() in it?";
    ++checked;
  }
  EXPECT_GE(checked, 1);
}
#endif

}  // namespace
}  // namespace evd
