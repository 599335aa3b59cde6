// The hot-pixel memory (stages/hot_pixel_memory.hpp): a pixel the model keeps removing loses its
// other events while that lasts, and only then; what it removes itself does not count.
#include <gtest/gtest.h>

#include <random>
#include <stdexcept>
#include <vector>

#include "model/gnn_transformer.hpp"
#include "stages/hot_pixel_memory.hpp"

namespace evd {
namespace {

HotPixelMemoryParams params(std::uint32_t min_removed, std::int64_t bin_us, double share) {
  HotPixelMemoryParams p;
  p.min_removed = min_removed;
  p.bin_us = bin_us;
  p.min_share = share;
  return p;
}

TEST(HotPixelMemory, APixelWithEnoughRemovedEventsLosesTheRestUntilTheModelStops) {
  const Geometry g{8, 8};
  HotPixelMemory memory(g, params(3, 1000, 0.0));
  std::int64_t t = 0;
  auto at = [&](int x, int y) { return Event{t += 10, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), 1}; };
  EXPECT_TRUE(memory.decide(at(2, 2), true));
  for (int i = 0; i < 2; ++i) EXPECT_FALSE(memory.decide(at(2, 2), false));
  EXPECT_TRUE(memory.decide(at(2, 2), true)) << "two removed: below the bar";
  EXPECT_TRUE(memory.decide(at(3, 2), true)) << "another pixel";
  EXPECT_FALSE(memory.decide(at(2, 2), false));
  EXPECT_FALSE(memory.decide(at(2, 2), true)) << "three removed: held to be hot";
  EXPECT_FALSE(memory.decide(at(2, 2), true)) << "what the memory removes is not counted, and the bar still holds";
  EXPECT_TRUE(memory.decide(at(3, 2), true));
  // The next bin still sees the previous one's count; the one after it forgets.
  t = 1500;
  EXPECT_FALSE(memory.decide(at(2, 2), true));
  t = 2500;
  EXPECT_TRUE(memory.decide(at(2, 2), true)) << "two bins later the pixel is released";
  EXPECT_TRUE(memory.decide(Event{t, 8, 0, 1}, true)) << "outside the sensor: unchanged";
  EXPECT_FALSE(memory.decide(Event{t, 8, 0, 1}, false));
}

TEST(HotPixelMemory, APixelTheModelMostlyKeepsIsTheModelsCall) {
  const Geometry g{4, 4};
  HotPixelMemory memory(g, params(3, 1'000'000, 0.5));
  std::int64_t t = 0;
  const Event e{0, 1, 1, 0, {}};
  auto next = [&] { Event x = e; x.t = t += 5; return x; };
  for (int i = 0; i < 6; ++i) EXPECT_TRUE(memory.decide(next(), true));
  for (int i = 0; i < 3; ++i) EXPECT_FALSE(memory.decide(next(), false));
  EXPECT_TRUE(memory.decide(next(), true)) << "3 removed, but of 9";
  for (int i = 0; i < 4; ++i) memory.decide(next(), false);
  EXPECT_FALSE(memory.decide(next(), true)) << "7 removed of 14: half";
}

// The memory's promise spelled out the slow way: per event, the pixel's earlier events in the
// event's bin and the one before it, bins counted from the first event's and never going back.
TEST(HotPixelMemory, DecidesAsCountingEachPixelsPastDoes) {
  const Geometry g{5, 3};
  for (const std::uint64_t seed : {1u, 2u, 3u, 4u}) {
    std::mt19937_64 rng(seed);
    const HotPixelMemoryParams p = params(1 + static_cast<std::uint32_t>(seed % 3), 400, seed % 2 ? 0.0 : 0.5);
    HotPixelMemory memory(g, p);
    struct Past {
      int pixel;
      std::int64_t bin;
      bool removed;  // by the model
    };
    std::vector<Past> past;
    std::int64_t t = 1000, first = -1, bin = 0;
    for (int i = 0; i < 3000; ++i) {
      // Mostly small steps, sometimes a gap of one or several bins, sometimes a step back.
      const int kind = static_cast<int>(rng() % 100);
      t += kind < 3 ? static_cast<std::int64_t>(rng() % 2000) : kind < 6 ? -static_cast<std::int64_t>(rng() % 50) : static_cast<std::int64_t>(rng() % 20);
      const int x = static_cast<int>(rng() % 5), y = static_cast<int>(rng() % 3), pixel = y * 5 + x;
      const bool model_keep = rng() % 3 != 0;
      if (first < 0) first = t;
      bin = std::max(bin, std::max<std::int64_t>(0, t - first) / p.bin_us);
      double removed = 0, all = 0;
      for (const Past& q : past)
        if (q.pixel == pixel && q.bin >= bin - 1) {
          all += 1;
          removed += q.removed;
        }
      const bool expected = model_keep && !(removed >= p.min_removed && removed >= p.min_share * all);
      ASSERT_EQ(memory.decide(Event{t, static_cast<std::int16_t>(x), static_cast<std::int16_t>(y), 1}, model_keep), expected)
          << "seed " << seed << ", event " << i;
      past.push_back({pixel, bin, !model_keep});
    }
  }
}

TEST(HotPixelMemory, RefusesWhatCannotWork) {
  EXPECT_THROW(HotPixelMemory(Geometry{}, params(3, 1000, 0)), std::invalid_argument);
  EXPECT_THROW(HotPixelMemory(Geometry{4, 4}, params(0, 1000, 0)), std::invalid_argument);
  EXPECT_THROW(HotPixelMemory(Geometry{4, 4}, params(3, 0, 0)), std::invalid_argument);
  EXPECT_THROW(HotPixelMemory(Geometry{4, 4}, params(3, 1000, 1.5)), std::invalid_argument);
}

TEST(HotPixelMemory, ModelFilesCarryItWithTheirOperatingPoint) {
  ModelSpec spec;
  OperatingPointParams op;
  op.hot_memory = params(40, 524'288, 0.35);
  spec.operating_point = op;
  const GnnTransformer model = GnnTransformer::random(spec, 3);
  ASSERT_TRUE(model.spec().operating_point);
  EXPECT_EQ(model.spec().operating_point->hot_memory, op.hot_memory);
  const auto meta = model.tensors().metadata;
  EXPECT_EQ(meta.at("hot_memory_min_removed"), "40");
  for (const auto& [key, bad] : std::vector<std::pair<std::string, std::string>>{
           {"hot_memory_min_removed", "0"}, {"hot_memory_bin_us", "-3"}, {"hot_memory_min_share", "2"}}) {
    auto broken = meta;
    broken[key] = bad;
    EXPECT_THROW(OperatingPointParams::from_metadata(broken), std::invalid_argument) << key << " = " << bad;
  }
  auto without = meta;  // files written before it decide as they did
  for (const char* key : {"hot_memory_min_removed", "hot_memory_bin_us", "hot_memory_min_share"}) without.erase(key);
  EXPECT_FALSE(OperatingPointParams::from_metadata(without)->hot_memory.on());
  EXPECT_EQ(GnnTransformer::random(ModelSpec{}, 3).with_operating_point(OperatingPointParams{}).tensors().metadata.count("hot_memory_min_removed"), 0u);
}

}  // namespace
}  // namespace evd
