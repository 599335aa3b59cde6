// AEDAT 3.1 (formats.md §2) from hand-built packets: valid and invalid events, a type to skip,
// a non-zero overflow counter, and a TIMESTAMP_RESET.
#include <gtest/gtest.h>

#include <evdenoise/reader.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

void put_le(std::string& s, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::string packet(int type, int source, std::int32_t overflow, const std::vector<std::pair<std::uint32_t, std::int32_t>>& events, int capacity = -1) {
  std::string s;
  if (capacity < 0) capacity = static_cast<int>(events.size());
  put_le(s, static_cast<std::uint16_t>(type), 2);
  put_le(s, static_cast<std::uint16_t>(source), 2);
  put_le(s, 8, 4);
  put_le(s, 4, 4);
  put_le(s, static_cast<std::uint32_t>(overflow), 4);
  put_le(s, static_cast<std::uint32_t>(capacity), 4);
  put_le(s, events.size(), 4);
  put_le(s, events.size(), 4);
  for (const auto& [data, ts] : events) {
    put_le(s, data, 4);
    put_le(s, static_cast<std::uint32_t>(ts), 4);
  }
  for (int i = static_cast<int>(events.size()); i < capacity; ++i) put_le(s, 0, 8);
  return s;
}

std::uint32_t polarity(int x, int y, int p, int valid = 1) {
  return (std::uint32_t(x) << 17) | (std::uint32_t(y) << 2) | (std::uint32_t(p) << 1) | std::uint32_t(valid);
}

const std::string kHeader = "#!AER-DAT3.1\r\n#Format: RAW\r\n#Source 1: DAVIS346\r\n#Start-Time: 2020\r\n#!END-HEADER\r\n";

TEST(Aedat3, DecodesPolarityPacketsWithOverflowAndSkipsOtherTypes) {
  test::ScratchDir dir;
  const std::string path = dir.file("a.aedat3");
  std::string bytes = kHeader;
  bytes += packet(1, 1, 0, {{polarity(1, 2, 1), 100}, {polarity(3, 4, 0, 0), 101}, {polarity(345, 259, 0), 102}}, 5);
  bytes += packet(3, 1, 0, {{0, 0}, {0, 0}});  // IMU6: skipped by size
  bytes += packet(1, 1, 2, {{polarity(5, 6, 1), 7}});
  test::write_bytes(path, bytes);
  auto reader = open_reader(path);
  EXPECT_EQ(reader->format(), Format::aedat3);
  EXPECT_EQ(reader->geometry(), (Geometry{346, 260}));
  EventChunk all, c;
  while (reader->read(c)) all.append(c);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all.events[0], (Event{100, 1, 2, 1}));
  EXPECT_EQ(all.events[1], (Event{102, 345, 259, 0}));
  EXPECT_EQ(all.events[2], (Event{(std::int64_t{2} << 31) | 7, 5, 6, 1}));
  EXPECT_EQ(reader->stats().skipped.at("invalid polarity events"), 1u);
  EXPECT_EQ(reader->stats().skipped.at("imu6 packets"), 1u);
}

TEST(Aedat3, TimestampResetFailsClearlyAfterTheEventsBeforeIt) {
  test::ScratchDir dir;
  const std::string path = dir.file("reset.aedat3");
  std::string bytes = kHeader;
  bytes += packet(1, 1, 0, {{polarity(1, 2, 1), 100}});
  const std::size_t special_body = bytes.size() + 28;
  bytes += packet(0, 1, 0, {{(1u << 1) | 1u, 200}});  // TIMESTAMP_RESET, valid
  bytes += packet(1, 1, 0, {{polarity(1, 2, 1), 3}});
  test::write_bytes(path, bytes);
  auto reader = open_reader(path);
  EventChunk c;
  ASSERT_TRUE(reader->read(c));
  EXPECT_EQ(c.size(), 1u);
  try {
    reader->read(c);
    FAIL() << "a TIMESTAMP_RESET went through";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.offset(), special_body);
    EXPECT_NE(std::string(e.what()).find("TIMESTAMP_RESET"), std::string::npos);
  }
}

TEST(Aedat3, WrapsLibcaerRecordsFromARealStream) {
  EVD_REQUIRE_SHARED(payload, "ros-event-camera-codecs/libcaer_rollover.libcaer-payload.bin");
  // Cut the real stream into packets of 1000 records with the overflow counter libcaer would keep.
  const std::string records = test::read_bytes(payload);
  const std::size_t n = records.size() / 8;
  std::string bytes = "#!AER-DAT3.1\r\n#Format: RAW\r\n#Source 1: DVXplorer\r\n#!END-HEADER\r\n";
  std::int32_t overflow = 0;
  std::int64_t previous = -1;
  for (std::size_t start = 0; start < n; start += 1000) {
    std::vector<std::pair<std::uint32_t, std::int32_t>> events;
    for (std::size_t i = start; i < std::min(n, start + 1000); ++i) {
      const auto* r = reinterpret_cast<const unsigned char*>(records.data() + 8 * i);
      const std::uint32_t data = r[0] | (r[1] << 8) | (r[2] << 16) | (std::uint32_t(r[3]) << 24);
      const std::int32_t ts = static_cast<std::int32_t>(r[4] | (r[5] << 8) | (r[6] << 16) | (std::uint32_t(r[7]) << 24));
      if (previous >= 0 && ts < previous && !events.empty()) {
        bytes += packet(1, 1, overflow, events);
        events.clear();
      }
      if (previous >= 0 && ts < previous) ++overflow;
      previous = ts;
      events.emplace_back(data, ts);
    }
    if (!events.empty()) bytes += packet(1, 1, overflow, events);
  }
  test::ScratchDir dir;
  const std::string path = dir.file("rollover.aedat3");
  test::write_bytes(path, bytes);
  const EventChunk all = read_all(path);
  ReaderOptions o;
  o.format = Format::libcaer;
  o.geometry = {640, 480};
  const EventChunk reference = read_all(payload, o);
  ASSERT_EQ(all.size(), 334'331u);
  EXPECT_EQ(all.events, reference.events);
}

}  // namespace
}  // namespace evd
