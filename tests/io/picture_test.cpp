// Pictures: events land on their pixels in their class's colour (the last one on top), over a
// dimmed frame; PNG files carry the expected size; `evdenoise render` refuses what it cannot do.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <cstdlib>

#include "io/chart.hpp"
#include "io/picture.hpp"
#include "tests/support.hpp"

namespace evd {
namespace {

Rgb pixel(RgbImage& image, int x, int y) {
  const std::uint8_t* p = image.at(x, y);
  return {p[0], p[1], p[2]};
}
bool same(Rgb a, Rgb b) { return a.r == b.r && a.g == b.g && a.b == b.b; }

TEST(Picture, EventsPaintTheirPixelsAtScaleOverTheFrame) {
  const Geometry g{5, 4};
  const std::vector<Event> events{{10, 0, 0, 1}, {11, 4, 3, 0}, {12, 4, 3, 1}};
  const std::vector<EventClass> classes{EventClass::real, EventClass::noise, EventClass::real_removed};
  ApsFrame frame;
  frame.width = 5;
  frame.height = 4;
  frame.pixels.assign(20, 200);
  RgbImage image = paint_events(g, events, classes, &frame, 2);
  ASSERT_EQ(image.width, 10);
  ASSERT_EQ(image.height, 8);
  EXPECT_TRUE(same(pixel(image, 0, 0), colour_of(EventClass::real)));
  EXPECT_TRUE(same(pixel(image, 1, 1), colour_of(EventClass::real)));
  EXPECT_TRUE(same(pixel(image, 9, 7), colour_of(EventClass::real_removed)));  // the later event, bottom-right corner
  EXPECT_EQ(pixel(image, 4, 4).r, 120);  // the frame, dimmed to 3/5
  EXPECT_EQ(pixel(image, 4, 4).g, 120);
  const RgbImage black = paint_events(g, events, classes, nullptr, 1);
  EXPECT_EQ(black.rgb[3 * 7], 0);
}

TEST(Picture, PngHeaderHasTheImageSize) {
  test::ScratchDir dir;
  RgbImage image(7, 3);
  write_png(dir.file("a.png"), image);
  const std::string bytes = test::read_bytes(dir.file("a.png"));
  ASSERT_GT(bytes.size(), 24u);
  EXPECT_EQ(bytes.substr(1, 3), "PNG");
  const auto be32 = [&](std::size_t at) {
    return (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at])) << 24) | (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 1])) << 16) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 2])) << 8) | static_cast<unsigned char>(bytes[at + 3]);
  };
  EXPECT_EQ(be32(16), 7u);
  EXPECT_EQ(be32(20), 3u);
  EXPECT_THROW(write_png(dir.file("no/such/dir.png"), image), FormatError);
}

TEST(Picture, RenderCommandOnARealRecording) {
  EVD_REQUIRE_SHARED(demo, "emlb-demo-davis346/demo-01.aedat4");
  test::ScratchDir dir;
  ASSERT_EQ(test::run_cli("render " + demo + " " + dir.file("f.png") + " --frame --window 20"), 0);
  EXPECT_EQ(test::read_bytes(dir.file("f.png")).substr(1, 3), "PNG");
  EXPECT_NE(test::run_cli("render " + demo + " " + dir.file("l.png") + " --labels"), 0);  // the recording has no labels
  ASSERT_EQ(test::run_cli("inject " + demo + " " + dir.file("n.h5")), 0);
  ASSERT_EQ(test::run_cli("render " + dir.file("n.h5") + " " + dir.file("n.png") + " --labels"), 0);
  EXPECT_NE(test::run_cli("render " + dir.file("n.h5") + " " + dir.file("x.png") + " --frame"), 0);  // HDF5: no frames
  // Decisions from `filter`, with the labels: the confusion classes; the wrong recording's decisions are refused.
  ASSERT_EQ(test::run_cli("model init " + dir.file("m.safetensors")), 0);
  ASSERT_EQ(test::run_cli("filter " + dir.file("n.h5") + " " + dir.file("k.h5") + " --model " + dir.file("m.safetensors") + " --decisions " + dir.file("d.txt")), 0);
  EXPECT_EQ(test::run_cli("render " + dir.file("n.h5") + " " + dir.file("c.png") + " --labels --decisions " + dir.file("d.txt")), 0);
  EXPECT_NE(test::run_cli("render " + demo + " " + dir.file("w.png") + " --decisions " + dir.file("d.txt")), 0);
}

TEST(Chart, WritesStackedChartsAsPngAndRefusesAnUnwritablePath) {
  test::ScratchDir dir;
  Chart roc{"ROC", "FPR", "TPR", 0.0, 1.0, 0.0, 1.0, true, {{"a", {0, 0.2, 1}, {0, 0.8, 1}, false, true}}};
  Chart gaps{"gaps", "t", "y", std::nullopt, std::nullopt, std::nullopt, std::nullopt, false,
             {{"b", {0, 1, 2, 3}, {0.5, std::nan(""), 0.25, 0.75}, true, false}}};  // a NaN breaks the line
  write_charts_png(dir.file("c.png"), {roc, gaps}, 640, 300);
  const ApsFrame png = read_png_gray(dir.file("c.png"));
  EXPECT_EQ(png.width, 640);
  EXPECT_EQ(png.height, 600);
  // Something was drawn: the picture is not one flat colour.
  EXPECT_NE(*std::min_element(png.pixels.begin(), png.pixels.end()), *std::max_element(png.pixels.begin(), png.pixels.end()));
  EXPECT_THROW(write_charts_png(dir.file("no/such/dir.png"), {roc}), FormatError);
}

TEST(Picture, AnEventsClassFollowsWhatIsKnownOfIt) {
  EXPECT_EQ(event_class(1, std::nullopt, std::nullopt), EventClass::on);
  EXPECT_EQ(event_class(0, std::nullopt, std::nullopt), EventClass::off);
  EXPECT_EQ(event_class(1, true, std::nullopt), EventClass::real);
  EXPECT_EQ(event_class(1, std::nullopt, false), EventClass::removed);
  EXPECT_EQ(event_class(1, true, false), EventClass::real_removed);
  EXPECT_EQ(event_class(0, false, true), EventClass::noise_kept);
}

}  // namespace
}  // namespace evd
