// Text and CSV (formats.md §8): units, comments, labels, geometry lines, errors with line numbers.
#include <gtest/gtest.h>

#include <evdenoise/reader.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

EventChunk read_text(const std::string& content, ReaderOptions o = {}, const char* name = "events.txt") {
  test::ScratchDir dir;
  const std::string path = dir.file(name);
  test::write_bytes(path, content);
  return read_all(path, o);
}

TEST(TextFormat, SecondsRoundToNearestMicrosecond) {
  const EventChunk c = read_text("346 260\n0.0000014 1 2 1\n1.2534399999999999 3 4 0\n1643243628.737093 5 6 -1\n");
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c.events[0].t, 1);
  EXPECT_EQ(c.events[1].t, 1'253'440);
  EXPECT_EQ(c.events[2].t, 1'643'243'628'737'093);
  EXPECT_EQ(c.events[2].p, 0);  // -1 means OFF
}

TEST(TextFormat, IntegerMicrosecondsWithAuto) {
  const EventChunk c = read_text("# geometry 10x10\n100 1 2 1\n250 3 4 0\n");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.events[1].t, 250);
}

TEST(TextFormat, ExponentNotationIsSeconds) {
  const EventChunk c = read_text("# geometry 10x10\n1.5e-3 1 2 1\n");
  EXPECT_EQ(c.events.at(0).t, 1500);
}

TEST(TextFormat, V2eStyleWithLabelColumnAndComments) {
  const EventChunk c = read_text("#!events.txt\n# This is a v2e file\n# geometry 346x260\n0.000010 5 6 1 1\n\n0.000020 7 8 0 0\n");
  ASSERT_EQ(c.size(), 2u);
  ASSERT_TRUE(c.has_labels());
  EXPECT_EQ(c.labels, (std::vector<std::uint8_t>{1, 0}));
}

TEST(TextFormat, CsvWithHeaderRow) {
  ReaderOptions o;
  o.geometry = {20, 20};
  const EventChunk c = read_text("t,x,y,p\n5, 1, 2, 1\n6,19,19,0\n", o, "e.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c.events[1], (Event{6, 19, 19, 0}));
}

TEST(TextFormat, ErrorsNameTheLine) {
  test::ScratchDir dir;
  const std::string path = dir.file("bad.txt");
  test::write_bytes(path, "# geometry 10x10\n1 1 1 1\n2 1 1 1\n3 1 x 1\n4 1 1 1\n");
  auto reader = open_reader(path);
  EventChunk chunk;
  ASSERT_TRUE(reader->read(chunk));
  EXPECT_EQ(chunk.size(), 2u);  // the events before the bad line are delivered first
  try {
    reader->read(chunk);
    FAIL() << "no error for a bad y";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.offset(), 4u);
    EXPECT_NE(std::string(e.what()).find("line 4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("column 3"), std::string::npos) << e.what();
  }
}

TEST(TextFormat, NoGeometryIsAClearError) {
  test::ScratchDir dir;
  const std::string path = dir.file("nogeometry.txt");
  test::write_bytes(path, "1 1 1 1\n");
  EXPECT_THROW(open_reader(path), FormatError);
}

// For `evdenoise info`: a file with no geometry is described rather than refused; the events pass
// whatever their coordinates, so that their ranges can be observed.
TEST(TextFormat, NoGeometryOpensWhenOptionalAndPassesEveryEvent) {
  test::ScratchDir dir;
  const std::string path = dir.file("nogeometry.txt");
  test::write_bytes(path, "1 0 0 1\n2 1200 700 0\n3 -1 5 1\n");
  ReaderOptions optional;
  optional.geometry_optional = true;
  auto reader = open_reader(path, optional);
  EXPECT_FALSE(reader->geometry_given());
  EventChunk all, chunk;
  while (reader->read(chunk)) all.events.insert(all.events.end(), chunk.events.begin(), chunk.events.end());
  ASSERT_EQ(all.events.size(), 2u);  // the negative x is counted, not passed
  EXPECT_EQ(all.events[1].x, 1200);
  EXPECT_EQ(all.events[1].y, 700);
  EXPECT_EQ(reader->stats().out_of_geometry, 1u);
  optional.geometry = {640, 480};  // one that is given still rules
  EXPECT_TRUE(open_reader(path, optional)->geometry_given());

  std::string said;
  ASSERT_EQ(test::run_cli("info " + path, &said), 0);
  EXPECT_NE(said.find("geometry        unknown"), std::string::npos) << said;
  EXPECT_NE(said.find("x range         0..1200"), std::string::npos) << said;
  EXPECT_NE(said.find("y range         0..700"), std::string::npos) << said;
  EXPECT_NE(test::run_cli("filter " + path + " " + dir.file("out.txt") + " --filter nnb"), 0);  // still asks for a geometry
}

}  // namespace
}  // namespace evd
