// AEDAT 2.0 (formats.md §1): DAVIS and DVS128 addresses, the flips to top-left, bit 10, wraps.
#include <gtest/gtest.h>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

void put_be32(std::string& s, std::uint32_t v) {
  for (int i = 3; i >= 0; --i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
std::uint32_t get_be32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(s[at + i]);
  return v;
}
std::uint32_t davis(int raw_x, int raw_y, int p, int bit10 = 0, int bit31 = 0) {
  return (std::uint32_t(bit31) << 31) | (std::uint32_t(raw_y) << 22) | (std::uint32_t(raw_x) << 12) |
         (std::uint32_t(p) << 11) | (std::uint32_t(bit10) << 10);
}

TEST(Aedat2, WrittenDavisAddressesFollowTheFormula) {
  test::ScratchDir dir;
  const std::string path = dir.file("davis.aedat");
  WriterOptions wo;
  wo.geometry = {346, 260};
  EventChunk events;
  events.events = {Event{10, 0, 0, 1}, Event{20, 345, 259, 0}, Event{30, 100, 7, 1}};
  events.labels = {kReal, kNoise, kReal};
  auto w = open_writer(path, wo);
  w->write(events);
  w->close();
  const std::string bytes = test::read_bytes(path);
  const std::size_t body = bytes.find("#End Of ASCII Header\r\n") + 22;
  ASSERT_EQ(bytes.size() - body, 24u);
  EXPECT_EQ(get_be32(bytes, body), davis(345, 259, 1));
  EXPECT_EQ(get_be32(bytes, body + 8), davis(0, 0, 0, /*noise*/ 1));
  EXPECT_EQ(get_be32(bytes, body + 16), davis(345 - 100, 259 - 7, 1));
  EXPECT_EQ(get_be32(bytes, body + 20), 30u);
  const EventChunk back = read_all(path);
  EXPECT_EQ(back.events, events.events);
  EXPECT_EQ(back.labels, events.labels);
}

TEST(Aedat2, V2eFileWithoutEndLineAndBit10NoiseLabels) {
  test::ScratchDir dir;
  const std::string path = dir.file("v2e.aedat");
  std::string bytes = "#!AER-DAT2.0\r\n# This is a raw AE data file created by v2e\r\n";
  put_be32(bytes, davis(10, 20, 1, 0));
  put_be32(bytes, 5);
  put_be32(bytes, davis(11, 21, 0, 1));
  put_be32(bytes, 6);
  put_be32(bytes, davis(0, 0, 0, 0, 1));  // an APS sample
  put_be32(bytes, 7);
  test::write_bytes(path, bytes);
  ReaderOptions o;
  o.geometry = {346, 260};
  {
    auto reader = open_reader(path, o);
    EventChunk c;
    reader->read(c);
    ASSERT_EQ(c.size(), 1u);  // bit 10 = special by default: skipped and counted
    EXPECT_EQ(c.events[0], (Event{5, 335, 239, 1}));
    EXPECT_EQ(reader->stats().skipped.at("special events (bit 10)"), 1u);
    EXPECT_EQ(reader->stats().skipped.at("aps or imu samples"), 1u);
  }
  o.bit10 = Bit10Meaning::noise_label;
  const EventChunk c = read_all(path, o);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.labels, (std::vector<std::uint8_t>{kReal, kNoise}));
  EXPECT_EQ(c.events[1], (Event{6, 334, 238, 0}));
}

TEST(Aedat2, ThirtyTwoBitWrapIsUnwrappedAndSmallStepsAreCounted) {
  test::ScratchDir dir;
  const std::string path = dir.file("wrap.aedat");
  std::string bytes = "#!AER-DAT2.0\r\n# AEChip: ch.unizh.ini.jaer.chip.retina.DVS128\r\n#End Of ASCII Header\r\n";
  for (std::uint32_t t : {0xFFFFFFF0u, 0xFFFFFFFFu, 0x00000004u, 0x00000002u}) {
    put_be32(bytes, 0x0102);
    put_be32(bytes, t);
  }
  test::write_bytes(path, bytes);
  auto reader = open_reader(path);
  EventChunk c;
  reader->read(c);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c.events[2].t, (std::int64_t{1} << 32) + 4);
  EXPECT_EQ(c.events[3].t, (std::int64_t{1} << 32) + 4);  // 2 < 4: a step back, clamped and counted
  EXPECT_EQ(reader->stats().wraps, 1u);
  EXPECT_EQ(reader->stats().backwards_steps, 1u);
  // DVS128: raw x = (0x0102 >> 1) & 0x7F = 1, raw y = 1, bit 0 = 0 is ON.
  EXPECT_EQ(c.events[0].x, 126);
  EXPECT_EQ(c.events[0].y, 126);
  EXPECT_EQ(c.events[0].p, 1);
}

}  // namespace
}  // namespace evd
