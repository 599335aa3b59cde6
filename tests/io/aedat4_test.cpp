// AEDAT 4.0 beyond the events (formats.md §3): the packet table and the APS frames.
#include <gtest/gtest.h>

#include "io/aedat4_table.hpp"
#include "io/aps_frames.hpp"
#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

TEST(Aedat4Table, RealFileTableEntriesPointAtPacketHeaders) {
  EVD_REQUIRE_SHARED(path, "emlb-demo-davis346/demo-01.aedat4");
  const auto table = read_aedat4_table(path);
  ASSERT_EQ(table.size(), 1086u);
  EXPECT_EQ(table.front().header_offset, 3150u);  // 14 + 4 + 3,132
  std::int64_t events = 0;
  for (const auto& e : table)
    if (e.stream_id == 0) events += e.elements;
  EXPECT_EQ(events, 319'512);
}

TEST(Aedat4Table, WrittenTableDescribesEveryPacket) {
  test::ScratchDir dir;
  const Geometry g{346, 260};
  const EventChunk events = test::random_stream(g, 20'000, 1'600'000'000'000'000, 5, false);
  for (auto compression : {Aedat4Compression::none, Aedat4Compression::lz4, Aedat4Compression::zstd}) {
    const std::string path = dir.file("t.aedat4");
    test::write_events(path, events, g, compression);
    const auto table = read_aedat4_table(path);
    ASSERT_EQ(table.size(), 3u);  // 8192 + 8192 + 3616
    EXPECT_EQ(table[0].elements + table[1].elements + table[2].elements, 20'000);
    EXPECT_EQ(table[0].first_t, events.events.front().t);
    EXPECT_EQ(table[2].last_t, events.events.back().t);
    EXPECT_EQ(table[0].header_offset + 8 + static_cast<std::uint64_t>(table[0].size), table[1].header_offset);
  }
}

TEST(ApsFrames, Demo01HasThirteenFramesOfTheSensorSize) {
  EVD_REQUIRE_SHARED(path, "emlb-demo-davis346/demo-01.aedat4");
  std::vector<std::int64_t> times;
  std::size_t bright = 0;
  const std::size_t n = for_each_aps_frame(path, [&](const ApsFrame& f) {
    EXPECT_EQ(f.width, 346);
    EXPECT_EQ(f.height, 260);
    EXPECT_EQ(f.pixels.size(), 346u * 260u);
    for (auto p : f.pixels) bright += p > 0;
    times.push_back(f.t);
  });
  EXPECT_EQ(n, 13u);
  EXPECT_TRUE(std::is_sorted(times.begin(), times.end()));
  EXPECT_GT(bright, 0u);  // real images, not zero buffers
}

TEST(ApsFrames, FileWithoutFramesHasNone) {
  EVD_REQUIRE_SHARED(path, "tonic-dvxplorer/sample.aedat4");
  EXPECT_EQ(for_each_aps_frame(path, [](const ApsFrame&) {}), 0u);
}

}  // namespace
}  // namespace evd
