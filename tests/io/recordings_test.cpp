// Every recording in ../shared/data reads with the counts, ranges, polarity balance and first
// and last timestamps its PROVENANCE.md (and formats.md "Test against") gives.
#include <gtest/gtest.h>

#include <evdenoise/reader.hpp>
#include <evdenoise/summary.hpp>
#include "tests/support.hpp"

namespace evd {
namespace {

struct Expected {
  const char* name;
  const char* file;
  Format format;
  Format forced = Format::unknown;  // headerless files
  Geometry given{};                 // files that give no geometry
  Geometry geometry{};
  std::uint64_t events = 0;
  int min_x = 0, max_x = 0, min_y = 0, max_y = 0;
  std::uint64_t off = 0, on = 0;
  std::int64_t first_t = 0, last_t = 0;
  std::uint64_t label_real = 0, label_zero = 0;
  std::uint64_t wraps = 0;
};

void PrintTo(const Expected& c, std::ostream* os) { *os << c.name; }

class Recording : public ::testing::TestWithParam<Expected> {};

TEST_P(Recording, MatchesProvenance) {
  const Expected& x = GetParam();
  EVD_REQUIRE_SHARED(path, x.file);
  ReaderOptions options;
  options.format = x.forced;
  options.geometry = x.given;
  options.backwards = BackwardsPolicy::fail;  // every sample is monotonic: a step back is a bug
  auto reader = open_reader(path, options);
  EXPECT_EQ(reader->format(), x.format);
  EXPECT_EQ(reader->geometry(), x.geometry);
  StreamSummary s;
  EventChunk chunk;
  while (reader->read(chunk, 10'000)) s.add(chunk);
  EXPECT_EQ(s.events, x.events);
  EXPECT_EQ(s.min_x, x.min_x);
  EXPECT_EQ(s.max_x, x.max_x);
  EXPECT_EQ(s.min_y, x.min_y);
  EXPECT_EQ(s.max_y, x.max_y);
  EXPECT_EQ(s.off(), x.off);
  EXPECT_EQ(s.on, x.on);
  EXPECT_EQ(s.first_t, x.first_t);
  EXPECT_EQ(s.last_t, x.last_t);
  EXPECT_EQ(s.non_monotonic, 0u);
  EXPECT_EQ(reader->stats().out_of_geometry, 0u);
  EXPECT_EQ(reader->stats().backwards_steps, 0u);
  EXPECT_EQ(reader->stats().wraps, x.wraps);
  EXPECT_EQ(s.label_real, x.label_real);
  EXPECT_EQ(s.labelled - s.label_real, x.label_zero);
}

const Geometry kDavis346{346, 260};

INSTANTIATE_TEST_SUITE_P(
    SharedData, Recording,
    ::testing::Values(
        Expected{"edvs128_aedat2", "edvs128-aedat2/DVS128-2017-03-21-short.aedat", Format::aedat2, {}, {}, {128, 128},
                 130'114, 0, 127, 0, 127, 55'123, 74'991, 113'476'330, 119'657'829},
        Expected{"emlb_demo01_aedat4", "emlb-demo-davis346/demo-01.aedat4", Format::aedat4, {}, {}, kDavis346, 319'512,
                 0, 345, 0, 259, 152'776, 166'736, 1'643'243'628'737'093, 1'643'243'629'248'083},
        Expected{"aestream_davis_aedat4", "aestream-davis346/davis.aedat4", Format::aedat4, {}, {}, kDavis346, 117'667,
                 0, 345, 0, 259, 45'304, 72'363, 1'633'953'690'975'950, 1'633'953'691'105'949},
        Expected{"tonic_dvxplorer_aedat4", "tonic-dvxplorer/sample.aedat4", Format::aedat4, {}, {}, {320, 240}, 111'954,
                 0, 319, 0, 239, 56'931, 55'023, 1'605'537'493'718'345, 1'605'537'494'308'262},
        Expected{"evt2_sample", "prophesee-expelliarmus/evt2_sample.raw", Format::evt2, {}, {}, {640, 480}, 539'481, 60,
                 599, 18, 475, 171'626, 367'855, 1'317'888, 1'367'888},
        Expected{"evt2_sparklers", "prophesee-expelliarmus/sparklers.raw", Format::evt2, {}, {}, {640, 480}, 521'252, 0,
                 639, 0, 479, 335'391, 185'861, 913'716'224, 913'812'095},
        Expected{"evt3_sample", "prophesee-expelliarmus/evt3_sample.raw", Format::evt3, {}, {}, {1280, 720}, 219'596, 0,
                 1279, 0, 719, 104'064, 115'532, 11'718'656, 11'727'457},
        Expected{"evt3_pedestrians", "prophesee-expelliarmus/evt3_test_pedestrians.raw", Format::evt3, {}, {},
                 {1280, 720}, 5'000, 11, 1279, 22, 698, 2'106, 2'894, 5'840'504, 5'885'714},
        Expected{"ncars_dat", "prophesee-expelliarmus/NCARS_obj_004397_td.dat", Format::dat, {}, {64, 64}, {64, 64},
                 4'407, 0, 53, 1, 60, 2'736, 1'671, 0, 99'937},
        Expected{"ros_evt3_trigger_payload", "ros-event-camera-codecs/test_data_evt3_trigger.evt3-payload.bin",
                 Format::evt3, Format::evt3, {1280, 720}, {1280, 720}, 82'469, 0, 1279, 0, 719, 41'030, 41'439,
                 14'224'870, 15'476'187},
        Expected{"ros_libcaer_rollover_payload", "ros-event-camera-codecs/libcaer_rollover.libcaer-payload.bin",
                 Format::libcaer, Format::libcaer, {640, 480}, {640, 480}, 334'331, 0, 639, 0, 479, 152'423, 181'908,
                 2'146'490'012, 2'146'490'012LL + 1'999'986, 0, 0, 1},
        Expected{"domel_seq01_mat", "domel-ems-gtnn/DOMEL_Seq01.mat", Format::mat, {}, kDavis346, kDavis346, 483'630, 1,
                 345, 1, 259, 269'740, 213'890, 313'374, 1'958'524, 42'980, 440'650},
        Expected{"domel_seq02_mat", "domel-ems-gtnn/DOMEL_Seq02.mat", Format::mat, {}, kDavis346, kDavis346, 546'554, 1,
                 345, 1, 259, 297'921, 248'633, 0, 1'253'440, 52'176, 494'378},
        Expected{"domel_seq04_mat", "domel-ems-gtnn/DOMEL_Seq04.mat", Format::mat, {}, kDavis346, kDavis346, 184'169, 1,
                 345, 1, 259, 99'344, 84'825, 0, 939'948, 37'220, 146'949}),
    [](const ::testing::TestParamInfo<Expected>& info) { return std::string(info.param.name); });

// Re-checks of single records that formats.md gives.
EventChunk first_events(const std::string& path, ReaderOptions options = {}) {
  auto reader = open_reader(path, options);
  EventChunk chunk;
  reader->read(chunk, 8);
  return chunk;
}

TEST(RecordingDetails, Edvs128FirstRecordFlipsToTopLeft) {
  EVD_REQUIRE_SHARED(path, "edvs128-aedat2/DVS128-2017-03-21-short.aedat");
  const Event e = first_events(path).events.at(0);
  EXPECT_EQ(e.t, 113'476'330);
  EXPECT_EQ(e.x, 70);  // raw_x 57
  EXPECT_EQ(e.y, 125);  // raw_y 2
  EXPECT_EQ(e.p, 0);   // raw bit 0 = 1: OFF
}

TEST(RecordingDetails, Aedat4FirstEvents) {
  EVD_REQUIRE_SHARED(demo, "emlb-demo-davis346/demo-01.aedat4");
  EVD_REQUIRE_SHARED(sample, "tonic-dvxplorer/sample.aedat4");
  EXPECT_EQ(first_events(demo).events.at(0), (Event{1'643'243'628'737'093, 86, 145, 1}));
  EXPECT_EQ(first_events(sample).events.at(0), (Event{1'605'537'493'718'345, 154, 204, 0}));
}

TEST(RecordingDetails, Aedat4StreamsComeFromTheXml) {
  EVD_REQUIRE_SHARED(path, "tonic-dvxplorer/sample.aedat4");
  auto reader = open_reader(path);
  std::vector<int> ids;
  for (const auto& s : reader->streams()) ids.push_back(s.id);
  EXPECT_EQ(ids, (std::vector<int>{0, 2, 3}));  // not contiguous
  EXPECT_EQ(reader->streams().at(0).source, "DVXplorer_DXB00010");
}

TEST(RecordingDetails, Evt2FirstEvent) {
  EVD_REQUIRE_SHARED(path, "prophesee-expelliarmus/evt2_sample.raw");
  EXPECT_EQ(first_events(path).events.at(0), (Event{1'317'888, 237, 121, 1}));
}

TEST(RecordingDetails, LibcaerFirstRecordAndWrap) {
  EVD_REQUIRE_SHARED(path, "ros-event-camera-codecs/libcaer_rollover.libcaer-payload.bin");
  ReaderOptions o;
  o.format = Format::libcaer;
  o.geometry = {640, 480};
  const EventChunk all = read_all(path, o);
  EXPECT_EQ(all.events.at(0), (Event{2'146'490'012, 233, 349, 1}));
  // Raw time climbs to 2,147,483,644 at index 165,932 and wraps to 5 at 165,933.
  EXPECT_EQ(all.events.at(165'932).t, 2'147'483'644);
  EXPECT_EQ(all.events.at(165'933).t, (std::int64_t{1} << 31) + 5);
}

TEST(RecordingDetails, DomelFirstEventsAndIndexBase) {
  EVD_REQUIRE_SHARED(path, "domel-ems-gtnn/DOMEL_Seq01.mat");
  ReaderOptions o;
  o.geometry = {346, 260};
  const EventChunk as_stored = first_events(path, o);
  EXPECT_EQ(as_stored.events.at(0), (Event{313'374, 157, 143, 1}));
  EXPECT_EQ(as_stored.labels.at(0), 1);
  o.mat_index_base = 1;
  EXPECT_EQ(first_events(path, o).events.at(0), (Event{313'374, 156, 142, 1}));
}

TEST(RecordingDetails, DomelSecondsRoundToNearestMicrosecond) {
  EVD_REQUIRE_SHARED(path, "domel-ems-gtnn/DOMEL_Seq02.mat");
  ReaderOptions o;
  o.geometry = {346, 260};
  const EventChunk all = read_all(path, o);
  EXPECT_EQ(all.events.back().t, 1'253'440);  // stored as 1.2534399999999999 s
}

TEST(RecordingDetails, DatEqualsTheNumpyReference) {
  EVD_REQUIRE_SHARED(dat, "prophesee-expelliarmus/NCARS_obj_004397_td.dat");
  EVD_REQUIRE_SHARED(npy, "prophesee-expelliarmus/NCARS_obj_004397_td.reference.npy");
  ReaderOptions o;
  o.geometry = {64, 64};
  const EventChunk events = read_all(dat, o);
  // .npy v1: magic, version, uint16 header length, header, then packed records <i8 <i2 <i2 u1.
  const std::string bytes = test::read_bytes(npy);
  ASSERT_GT(bytes.size(), 10u);
  const auto header_len = static_cast<std::size_t>(static_cast<unsigned char>(bytes[8]) | (static_cast<unsigned char>(bytes[9]) << 8));
  const std::size_t body = 10 + header_len;
  ASSERT_EQ((bytes.size() - body) % 13, 0u);
  const std::size_t n = (bytes.size() - body) / 13;
  ASSERT_EQ(n, events.size());
  for (std::size_t i = 0; i < n; ++i) {
    const auto* r = reinterpret_cast<const unsigned char*>(bytes.data() + body + 13 * i);
    std::int64_t t = 0;
    for (int b = 7; b >= 0; --b) t = (t << 8) | r[b];
    const auto x = static_cast<std::int16_t>(r[8] | (r[9] << 8));
    const auto y = static_cast<std::int16_t>(r[10] | (r[11] << 8));
    ASSERT_EQ(events.events[i], (Event{t, x, y, r[12]})) << "record " << i;
  }
}

}  // namespace
}  // namespace evd
