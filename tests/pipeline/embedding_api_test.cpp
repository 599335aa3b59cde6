// What a program that embeds the denoiser sees: the public header alone, with no Eigen, oneTBB or
// pipeline-internal types in it, and a model loaded without the model's own header.
#include <evdenoise/denoiser.hpp>

#if defined(EIGEN_WORLD_VERSION) || defined(TBB_VERSION_MAJOR) || defined(__TBB_flow_graph_H)
#error "<evdenoise/denoiser.hpp> must not pull in Eigen or oneTBB"
#endif

#include <gtest/gtest.h>

#include <vector>

#include <evdenoise/model_error.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

TEST(EmbeddingApi, LoadsTheShippedModelAndDecidesEveryEvent) {
  const auto model = load_model(EVD_SOURCE_DIR "/data/models/default.safetensors");
  ASSERT_TRUE(model);
  const Geometry g{64, 48};
  const EventChunk stream = test::random_stream(g, 2000, 0, 7, false);
  Denoiser denoiser(model, {.geometry = g, .batch_size = 64, .threads = 2});
  denoiser.push(stream.events);
  denoiser.flush();
  std::vector<Decision> decisions;
  EXPECT_EQ(denoiser.pull(decisions), stream.events.size());
  EXPECT_EQ(denoiser.counts().in, stream.events.size());
}

TEST(EmbeddingApi, AModelFileThatIsNotOneIsAModelErrorNamingIt) {
  test::ScratchDir dir;
  const std::string path = dir.file("not-a-model.safetensors");
  test::write_bytes(path, "definitely not safetensors");
  try {
    load_model(path);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace evd
