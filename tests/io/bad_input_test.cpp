// Bad input: each fault gives a FormatError naming the file, the byte offset and the fault, and
// whatever was decoded before it is still delivered (reader.hpp's promise).
#include <gtest/gtest.h>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

struct Outcome {
  EventChunk delivered;
  bool failed = false;
  std::string file;
  std::uint64_t offset = 0;
  std::string message;
};

Outcome read_until_error(const std::string& path, ReaderOptions options = {}) {
  Outcome o;
  try {
    auto reader = open_reader(path, options);
    EventChunk chunk;
    while (reader->read(chunk, 1000)) o.delivered.append(chunk);
  } catch (const FormatError& e) {
    o.failed = true;
    o.file = e.file();
    o.offset = e.offset();
    o.message = e.what();
  }
  return o;
}

void expect_prefix(const EventChunk& full, const EventChunk& part) {
  ASSERT_LE(part.size(), full.size());
  for (std::size_t i = 0; i < part.size(); ++i) ASSERT_EQ(part.events[i], full.events[i]) << "event " << i;
}

struct TruncationCase {
  const char* name;
  const char* extension;
  std::size_t cut_from_end;  // a cut inside a record or packet
};

void PrintTo(const TruncationCase& c, std::ostream* os) { *os << c.name; }

class Truncated : public ::testing::TestWithParam<TruncationCase> {};

TEST_P(Truncated, ReportsOffsetAndKeepsEarlierEvents) {
  const auto& c = GetParam();
  test::ScratchDir dir;
  const Geometry g{346, 260};
  const EventChunk events = test::random_stream(g, 30'000, 1'000'000, 7, false);
  const std::string whole = dir.file(std::string("whole") + c.extension);
  std::string bytes = test::write_events(whole, events, g, Aedat4Compression::none);
  bytes.resize(bytes.size() - c.cut_from_end);
  const std::string cut = dir.file(std::string("cut") + c.extension);
  test::write_bytes(cut, bytes);
  const Outcome o = read_until_error(cut);
  ASSERT_TRUE(o.failed) << "a truncated " << c.name << " file read without error";
  EXPECT_EQ(o.file, cut);
  EXPECT_NE(o.message.find("byte offset"), std::string::npos) << o.message;
  EXPECT_GT(o.offset, 0u);
  EXPECT_LE(o.offset, bytes.size());
  EXPECT_GT(o.delivered.size(), 10'000u) << o.message;
  expect_prefix(events, o.delivered);
}

INSTANTIATE_TEST_SUITE_P(Formats, Truncated,
                         ::testing::Values(TruncationCase{"aedat2", ".aedat", 3}, TruncationCase{"dat", ".dat", 5},
                                           TruncationCase{"evt2", ".raw", 2},
                                           // the FileDataTable of 4 entries is ~250 bytes: cut into the last packet
                                           TruncationCase{"aedat4", ".aedat4", 2000}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(BadInput, TruncatedLibcaerRecord) {
  test::ScratchDir dir;
  std::string bytes(8 * 3 + 5, '\0');
  for (int i = 0; i < 3; ++i) {
    bytes[8 * i] = 1;      // valid, x = y = 0, OFF
    bytes[8 * i + 4] = static_cast<char>(i);  // t = i
  }
  const std::string path = dir.file("cut.libcaer");
  test::write_bytes(path, bytes);
  ReaderOptions o;
  o.geometry = {640, 480};
  const Outcome out = read_until_error(path, o);
  ASSERT_TRUE(out.failed);
  EXPECT_EQ(out.offset, 24u);
  EXPECT_EQ(out.delivered.size(), 3u);
}

TEST(BadInput, CorruptedLz4PacketInAedat4) {
  test::ScratchDir dir;
  const Geometry g{346, 260};
  const EventChunk events = test::random_stream(g, 30'000, 5, 3, false);  // 4 packets of 8192
  const std::string path = dir.file("bad.aedat4");
  std::string bytes = test::write_events(path, events, g, Aedat4Compression::lz4);
  // Find the second packet: 14 B magic, 4 B size S, S B header, then {id, size, body}.
  auto u32 = [&](std::size_t at) {
    return std::uint32_t(static_cast<unsigned char>(bytes[at])) | std::uint32_t(static_cast<unsigned char>(bytes[at + 1])) << 8 |
           std::uint32_t(static_cast<unsigned char>(bytes[at + 2])) << 16 | std::uint32_t(static_cast<unsigned char>(bytes[at + 3])) << 24;
  };
  const std::size_t first = 18 + u32(14);
  const std::size_t second = first + 8 + u32(first + 4);
  const std::size_t body = second + 8;
  for (std::size_t i = body + 20; i < body + 60; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
  test::write_bytes(path, bytes);
  const Outcome o = read_until_error(path);
  ASSERT_TRUE(o.failed);
  EXPECT_EQ(o.offset, body) << o.message;
  EXPECT_NE(o.message.find("LZ4"), std::string::npos) << o.message;
  EXPECT_EQ(o.delivered.size(), 8192u);
  expect_prefix(events, o.delivered);
}

TEST(BadInput, Aedat4HeaderSizePastEndOfFile) {
  test::ScratchDir dir;
  const std::string path = dir.file("garbage.aedat4");
  test::write_bytes(path, std::string("#!AER-DAT4.0\r\n\xff\xff\xff\x7f garbage", 26));
  const Outcome o = read_until_error(path);
  ASSERT_TRUE(o.failed);
  EXPECT_EQ(o.offset, 14u);
  EXPECT_NE(o.message.find("IOHeader"), std::string::npos) << o.message;
}

TEST(BadInput, Aedat4HeaderThatIsNotAFlatBuffer) {
  test::ScratchDir dir;
  const std::string path = dir.file("garbage.aedat4");
  std::string bytes = "#!AER-DAT4.0\r\n";
  bytes += std::string("\x20\x00\x00\x00", 4) + std::string(32, '\x7f');
  test::write_bytes(path, bytes);
  const Outcome o = read_until_error(path);
  ASSERT_TRUE(o.failed);
  EXPECT_NE(o.message.find("IOHeader is not a valid"), std::string::npos) << o.message;
}

TEST(BadInput, Aedat1FileIsRejectedClearly) {
  test::ScratchDir dir;
  const std::string path = dir.file("old.aedat");
  test::write_bytes(path, "#!AER-DAT1.0\r\n# old\r\n" + std::string(16, '\0'));
  const Outcome o = read_until_error(path);
  ASSERT_TRUE(o.failed);
  EXPECT_NE(o.message.find("not AEDAT 2.0"), std::string::npos) << o.message;
}

TEST(BadInput, RawHeaderWithoutFormat) {
  test::ScratchDir dir;
  const std::string path = dir.file("noformat.raw");
  test::write_bytes(path, "% date 2020-01-01\n% plugin_name hal_plugin_gen3_fx3\n% end\n" + std::string(16, '\0'));
  const Outcome o = read_until_error(path);
  ASSERT_TRUE(o.failed);
  EXPECT_NE(o.message.find("names no event format"), std::string::npos) << o.message;
}

TEST(BadInput, RawEvt21IsRejected) {
  test::ScratchDir dir;
  const std::string path = dir.file("evt21.raw");
  test::write_bytes(path, "% format EVT21;width=640;height=480\n% end\n" + std::string(16, '\0'));
  const Outcome o = read_until_error(path);
  ASSERT_TRUE(o.failed);
  EXPECT_NE(o.message.find("EVT 2.1"), std::string::npos) << o.message;
}

TEST(BadInput, DatWithWrongEventSize) {
  test::ScratchDir dir;
  const std::string path = dir.file("bad.dat");
  std::string bytes = "% Version 2\n% Width 64\n% Height 64\n";
  const std::size_t at = bytes.size();
  bytes += std::string("\x0c\x10", 2) + std::string(16, '\0');
  test::write_bytes(path, bytes);
  const Outcome o = read_until_error(path);
  ASSERT_TRUE(o.failed);
  EXPECT_EQ(o.offset, at + 1);
  EXPECT_NE(o.message.find("event size 16"), std::string::npos) << o.message;
}

TEST(BadInput, UnknownGeometryIsAClearError) {
  test::ScratchDir dir;
  const std::string path = dir.file("nogeometry.dat");
  test::write_bytes(path, "% Version 2\n" + std::string("\x00\x08", 2) + std::string(8, '\0'));
  const Outcome o = read_until_error(path);
  ASSERT_TRUE(o.failed);
  EXPECT_NE(o.message.find("geometry unknown"), std::string::npos) << o.message;
  ReaderOptions with;
  with.geometry = {64, 64};
  EXPECT_FALSE(read_until_error(path, with).failed);
}

TEST(BadInput, EventsOutsideTheGeometryAreCountedNotPassedOn) {
  test::ScratchDir dir;
  const Geometry big{640, 480};
  EventChunk events;
  events.events = {Event{10, 5, 5, 1}, Event{11, 400, 5, 1}, Event{12, 5, 300, 0}, Event{13, 345, 259, 0}};
  const std::string path = dir.file("big.dat");
  test::write_events(path, events, big);
  // The DAT header says 640x480; read it as a 346x260 stream by dropping its Width/Height.
  std::string bytes = test::read_bytes(path);
  for (const std::string key : {"% Width 640\n", "% Height 480\n"}) bytes.erase(bytes.find(key), key.size());
  test::write_bytes(path, bytes);
  ReaderOptions o;
  o.geometry = {346, 260};
  auto reader = open_reader(path, o);
  EventChunk all, chunk;
  while (reader->read(chunk)) all.append(chunk);
  EXPECT_EQ(all.size(), 2u);
  EXPECT_EQ(reader->stats().out_of_geometry, 2u);
  EXPECT_EQ(reader->stats().events, 2u);
}

TEST(BadInput, WriterRefusesEventsOutsideTheGeometry) {
  test::ScratchDir dir;
  EventChunk events;
  events.events = {Event{10, 5, 5, 1}, Event{11, 346, 5, 1}};
  for (const char* ext : {".aedat", ".aedat4", ".raw", ".dat", ".txt", ".h5"}) {
    WriterOptions wo;
    wo.geometry = {346, 260};
    auto writer = open_writer(dir.file(std::string("w") + ext), wo);
    try {
      writer->write(events);
      FAIL() << ext << " writer accepted x = 346 on a 346-wide sensor";
    } catch (const FormatError& e) {
      EXPECT_EQ(e.offset(), 1u) << ext;
      EXPECT_NE(std::string(e.what()).find("event index 1"), std::string::npos) << e.what();
    }
  }
}

TEST(BadInput, BackwardsTimestampsAreCountedAndHandledByPolicy) {
  test::ScratchDir dir;
  const std::string path = dir.file("back.txt");
  test::write_bytes(path, "# geometry 10x10\n100 1 1 1\n200 2 2 0\n150 3 3 1\n300 4 4 0\n");
  ReaderOptions o;
  o.time_unit = TimeUnit::microseconds;
  {
    auto reader = open_reader(path, o);
    const EventChunk all = read_all(path, o);
    ASSERT_EQ(all.size(), 4u);
    EXPECT_EQ(all.events[2].t, 200);  // clamped to its predecessor
  }
  {
    o.backwards = BackwardsPolicy::drop;
    auto reader = open_reader(path, o);
    EventChunk chunk;
    reader->read(chunk);
    EXPECT_EQ(chunk.size(), 3u);
    EXPECT_EQ(reader->stats().backwards_steps, 1u);
    EXPECT_EQ(reader->stats().largest_backwards_step_us, 50);
    EXPECT_EQ(reader->stats().dropped_backwards, 1u);
  }
  {
    o.backwards = BackwardsPolicy::fail;
    const Outcome out = read_until_error(path, o);
    ASSERT_TRUE(out.failed);
    EXPECT_EQ(out.offset, 2u);  // event index
    EXPECT_EQ(out.delivered.size(), 2u);
  }
}

TEST(BadInput, MissingFileNamesThePath) {
  const Outcome o = read_until_error("/nonexistent/dir/file.aedat4");
  ASSERT_TRUE(o.failed);
  EXPECT_EQ(o.file, "/nonexistent/dir/file.aedat4");
  EXPECT_NE(o.message.find("cannot open"), std::string::npos) << o.message;
}

TEST(BadInput, GarbageHdf5AndMatFiles) {
  test::ScratchDir dir;
  const std::string h5 = dir.file("bad.h5");
  test::write_bytes(h5, std::string("\x89HDF\r\n\x1a\n", 8) + std::string(100, '\x01'));
  EXPECT_TRUE(read_until_error(h5).failed);
  const std::string mat = dir.file("bad.mat");
  test::write_bytes(mat, "MATLAB 5.0 MAT-file" + std::string(200, '\x02'));
  EXPECT_TRUE(read_until_error(mat).failed);
}

}  // namespace
}  // namespace evd
