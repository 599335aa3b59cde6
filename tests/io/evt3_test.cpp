// EVT 3.0 (formats.md §6) from hand-built words, decoded as OpenEB's reference decoder does, and
// a real stream with its TIME_HIGH words removed.
#include <gtest/gtest.h>

#include <evdenoise/reader.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

enum : std::uint16_t { Y = 0x0, Y_EM = 0x1, X = 0x2, BASE_X = 0x3, V12 = 0x4, V8 = 0x5, T_LOW = 0x6, T_HIGH = 0x8, OTHERS = 0xE };
std::uint16_t w(std::uint16_t type, unsigned payload) { return static_cast<std::uint16_t>((type << 12) | (payload & 0xFFF)); }

std::string words(const std::vector<std::uint16_t>& ws) {
  std::string s;
  for (auto v : ws) {
    s.push_back(static_cast<char>(v & 0xFF));
    s.push_back(static_cast<char>(v >> 8));
  }
  return s;
}

struct Result {
  EventChunk events;
  std::unique_ptr<FormatError> error;
  ReadStats stats;
};

Result decode(const std::vector<std::uint16_t>& ws) {
  test::ScratchDir dir;
  const std::string path = dir.file("stream.evt3");
  test::write_bytes(path, words(ws));
  ReaderOptions o;
  o.format = Format::evt3;
  o.geometry = {1280, 720};
  Result r;
  auto reader = open_reader(path, o);
  try {
    EventChunk c;
    while (reader->read(c)) r.events.append(c);
  } catch (const FormatError& e) {
    r.error = std::make_unique<FormatError>(e);
  }
  r.stats = reader->stats();
  return r;
}

TEST(Evt3, AddressesVectorsAndTime) {
  const Result r = decode({w(Y, 5), w(T_HIGH, 1), w(T_LOW, 10), w(Y, 7), w(X, 3 | 0x800), w(BASE_X, 100), w(V12, 0b100000000101),
                           w(V8, 0x80), w(T_LOW, 11), w(X, 1)});
  ASSERT_FALSE(r.error);
  const std::int64_t base = 1 << 12;
  ASSERT_EQ(r.events.size(), 6u);
  EXPECT_EQ(r.events.events[0], (Event{base + 10, 3, 7, 1}));
  EXPECT_EQ(r.events.events[1], (Event{base + 10, 100, 7, 0}));
  EXPECT_EQ(r.events.events[2], (Event{base + 10, 102, 7, 0}));
  EXPECT_EQ(r.events.events[3], (Event{base + 10, 111, 7, 0}));
  EXPECT_EQ(r.events.events[4], (Event{base + 10, 112 + 7, 7, 0}));  // VECT_8 after base_x += 12
  EXPECT_EQ(r.events.events[5], (Event{base + 11, 1, 7, 0}));
  EXPECT_EQ(r.stats.skipped.at("words before the first TIME_HIGH"), 1u);
}

TEST(Evt3, ExposureMeasurementEventsAreSkippedButVectorsStillAdvance) {
  const Result r = decode({w(T_HIGH, 0), w(T_LOW, 1), w(Y_EM, 3), w(X, 4), w(BASE_X, 0), w(V12, 0xFFF), w(Y, 3), w(V8, 1), w(OTHERS, 0)});
  ASSERT_FALSE(r.error);
  ASSERT_EQ(r.events.size(), 1u);
  EXPECT_EQ(r.events.events[0].x, 12);
  EXPECT_EQ(r.stats.skipped.at("exposure-measurement (EM) events"), 13u);
  EXPECT_EQ(r.stats.skipped.at("OTHERS words"), 1u);
}

TEST(Evt3, SmallTimeLowStepBackIsNotAWrap) {
  // 811 -> 800 after a repeated TIME_HIGH, as in evt3_sample.raw.
  const Result r = decode({w(T_HIGH, 2), w(Y, 1), w(T_LOW, 811), w(X, 1), w(T_HIGH, 2), w(T_LOW, 800), w(X, 2), w(T_LOW, 812), w(X, 3)});
  ASSERT_FALSE(r.error);
  ASSERT_EQ(r.events.size(), 3u);
  EXPECT_EQ(r.events.events[1].t, 2 * 4096 + 811);  // clamped: a step back, counted, not a wrap
  EXPECT_EQ(r.stats.backwards_steps, 1u);
  EXPECT_EQ(r.events.events[2].t, 2 * 4096 + 812);
}

TEST(Evt3, TimeHighLoopAddsTwoToTheTwentyFour) {
  const Result r = decode({w(T_HIGH, 0xFFF), w(Y, 1), w(T_LOW, 5), w(X, 1), w(T_HIGH, 0), w(T_LOW, 6), w(X, 2)});
  ASSERT_FALSE(r.error);
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events.events[0].t, 0xFFF * 4096 + 5);
  EXPECT_EQ(r.events.events[1].t, (1 << 24) + 6);
  EXPECT_EQ(r.stats.wraps, 1u);
}

TEST(Evt3, MissingTimeHighWordsAreAnError) {
  const Result r = decode({w(T_HIGH, 3), w(Y, 1), w(T_LOW, 4000), w(X, 1), w(T_LOW, 90), w(X, 2)});
  ASSERT_TRUE(r.error);
  EXPECT_EQ(r.error->offset(), 8u);  // the fifth word
  EXPECT_NE(std::string(r.error->what()).find("TIME_HIGH words are missing"), std::string::npos) << r.error->what();
  EXPECT_EQ(r.events.size(), 1u);
}

TEST(Evt3, StreamWithoutAnyTimeHighIsAnError) {
  const Result r = decode({w(Y, 1), w(T_LOW, 4), w(X, 1)});
  ASSERT_TRUE(r.error);
  EXPECT_NE(std::string(r.error->what()).find("no TIME_HIGH"), std::string::npos);
}

TEST(Evt3, RealStreamWithTimeHighWordsRemoved) {
  EVD_REQUIRE_SHARED(path, "prophesee-expelliarmus/evt3_sample.raw");
  std::string bytes = test::read_bytes(path);
  const std::size_t header = 166;
  ASSERT_EQ(bytes[header - 1], '\n');
  std::string cut = bytes.substr(0, header);
  int kept_high = 0;
  for (std::size_t i = header; i + 1 < bytes.size(); i += 2) {
    const bool time_high = (static_cast<unsigned char>(bytes[i + 1]) >> 4) == 0x8;
    if (time_high && ++kept_high > 10) continue;  // drop every TIME_HIGH after the tenth
    cut.append(bytes, i, 2);
  }
  test::ScratchDir dir;
  const std::string bad = dir.file("no_time_high.raw");
  test::write_bytes(bad, cut);
  auto reader = open_reader(bad);
  EventChunk all, c;
  std::string message;
  try {
    while (reader->read(c, 4096)) all.append(c);
  } catch (const FormatError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("TIME_HIGH words are missing"), std::string::npos) << "decoded " << all.size() << " events without noticing";
  EXPECT_NE(message.find(bad), std::string::npos);
  EXPECT_GT(all.size(), 0u);
}

}  // namespace
}  // namespace evd
