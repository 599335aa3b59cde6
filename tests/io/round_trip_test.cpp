// Write, then read back: identical events (and labels, where the format holds them) for every
// writable format, on randomised streams with edge coordinates and large timestamps, and on a
// real recording.
#include <gtest/gtest.h>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

struct Case {
  const char* name;
  const char* extension;
  Format format;
  bool holds_labels;
  Geometry geometry;
  Aedat4Compression compression = Aedat4Compression::lz4;
};

EventChunk write_and_read(const std::string& path, const Case& c, const EventChunk& events, std::size_t chunk_size) {
  WriterOptions wo;
  wo.geometry = c.geometry;
  wo.aedat4_compression = c.compression;
  auto writer = open_writer(path, wo);
  for (std::size_t i = 0; i < events.size(); i += chunk_size) {
    EventChunk part;
    const std::size_t end = std::min(events.size(), i + chunk_size);
    part.events.assign(events.events.begin() + static_cast<std::ptrdiff_t>(i), events.events.begin() + static_cast<std::ptrdiff_t>(end));
    if (events.has_labels())
      part.labels.assign(events.labels.begin() + static_cast<std::ptrdiff_t>(i), events.labels.begin() + static_cast<std::ptrdiff_t>(end));
    writer->write(part);
  }
  writer->close();
  EXPECT_EQ(writer->events_written(), events.size());
  auto reader = open_reader(path);
  EXPECT_EQ(reader->format(), c.format);
  EXPECT_EQ(reader->geometry(), c.geometry);
  EXPECT_EQ(reader->has_labels(), c.holds_labels && events.has_labels());
  EventChunk back, chunk;
  while (reader->read(chunk, 777)) back.append(chunk);
  return back;
}

void expect_same(const EventChunk& expected, const EventChunk& actual, bool labels) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i)
    ASSERT_EQ(expected.events[i], actual.events[i]) << "event " << i << " t " << expected.events[i].t;
  if (labels) {
    ASSERT_EQ(expected.labels, actual.labels);
  } else {
    EXPECT_FALSE(actual.has_labels());
  }
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

class RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(RoundTrip, RandomStreamWithEdgesAndLargeTimestamps) {
  const Case& c = GetParam();
  test::ScratchDir dir;
  for (const std::int64_t t0 : {std::int64_t{0}, std::int64_t{1'643'243'628'737'093}}) {
    const EventChunk events = test::random_stream(c.geometry, 20'000, t0, 42, true);
    const EventChunk back = write_and_read(dir.file(std::string("events") + c.extension), c, events, 4096);
    expect_same(events, back, c.holds_labels);
  }
}

TEST_P(RoundTrip, StreamCrossingCounterWraps) {
  const Case& c = GetParam();
  test::ScratchDir dir;
  // Steps of just under 2^31 µs cross the 2^31 and 2^32 wraps of libcaer, AEDAT 2.0 and DAT, and
  // the 2^24 µs EVT 3.0 loop, several times.
  EventChunk events;
  std::int64_t t = (std::int64_t{1} << 32) - 5;
  for (int i = 0; i < 64; ++i) {
    events.events.push_back(Event{t, static_cast<std::int16_t>(i % c.geometry.width), static_cast<std::int16_t>(i % c.geometry.height), static_cast<std::uint8_t>(i & 1)});
    t += i % 2 ? 3 : (std::int64_t{1} << 31) - 1;
  }
  expect_same(events, write_and_read(dir.file(std::string("wraps") + c.extension), c, events, 10), false);
}

TEST_P(RoundTrip, EmptyStream) {
  const Case& c = GetParam();
  test::ScratchDir dir;
  expect_same(EventChunk{}, write_and_read(dir.file(std::string("empty") + c.extension), c, EventChunk{}, 1), false);
}

// A real recording of the case's sensor size: DAVIS346, DVS128, DVXplorer 640x480, Gen4 HD.
struct RealSource {
  const char* file;
  ReaderOptions options;
  std::size_t events;
};
RealSource real_recording_for(const Geometry& g) {
  ReaderOptions libcaer;
  libcaer.format = Format::libcaer;
  libcaer.geometry = {640, 480};
  if (g == Geometry{128, 128}) return {"edvs128-aedat2/DVS128-2017-03-21-short.aedat", {}, 130'114};
  if (g == Geometry{640, 480}) return {"ros-event-camera-codecs/libcaer_rollover.libcaer-payload.bin", libcaer, 334'331};
  if (g == Geometry{1280, 720}) return {"prophesee-expelliarmus/evt3_sample.raw", {}, 219'596};
  return {"emlb-demo-davis346/demo-01.aedat4", {}, 319'512};
}

TEST_P(RoundTrip, RealRecording) {
  const Case& c = GetParam();
  const RealSource source = real_recording_for(c.geometry);
  EVD_REQUIRE_SHARED(path, source.file);
  test::ScratchDir dir;
  const EventChunk events = read_all(path, source.options);
  ASSERT_EQ(events.size(), source.events);
  expect_same(events, write_and_read(dir.file(std::string("real") + c.extension), c, events, 65536), false);
}

const Geometry kDavis346{346, 260};

INSTANTIATE_TEST_SUITE_P(
    Formats, RoundTrip,
    ::testing::Values(Case{"text", ".txt", Format::text, true, kDavis346}, Case{"csv", ".csv", Format::csv, true, kDavis346},
                      Case{"aedat2_davis346", ".aedat", Format::aedat2, true, kDavis346},
                      Case{"aedat2_dvs128", ".aedat", Format::aedat2, false, {128, 128}},
                      Case{"aedat4_lz4", ".aedat4", Format::aedat4, false, kDavis346},
                      Case{"aedat4_none", ".aedat4", Format::aedat4, false, kDavis346, Aedat4Compression::none},
                      Case{"aedat4_lz4_high", ".aedat4", Format::aedat4, false, kDavis346, Aedat4Compression::lz4_high},
                      Case{"aedat4_zstd", ".aedat4", Format::aedat4, false, kDavis346, Aedat4Compression::zstd},
                      Case{"aedat4_zstd_high", ".aedat4", Format::aedat4, false, {640, 480}, Aedat4Compression::zstd_high},
                      Case{"evt2_davis346", ".raw", Format::evt2, false, kDavis346},
                      Case{"evt2_hd", ".raw", Format::evt2, false, {1280, 720}},
                      Case{"dat", ".dat", Format::dat, false, kDavis346}, Case{"hdf5", ".h5", Format::hdf5, true, kDavis346},
                      Case{"mat", ".mat", Format::mat, true, kDavis346}),
    [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace evd
