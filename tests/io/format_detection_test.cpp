// Format recognition by content first, by extension second (format.hpp).
#include <gtest/gtest.h>

#include <evdenoise/format.hpp>

namespace evd {
namespace {

TEST(FormatDetection, ByMagicAndHeaderLines) {
  EXPECT_EQ(detect_format_by_content("#!AER-DAT4.0\r\n..."), Format::aedat4);
  EXPECT_EQ(detect_format_by_content("#!AER-DAT3.1\r\n"), Format::aedat3);
  EXPECT_EQ(detect_format_by_content("#!AER-DAT2.0\r\n"), Format::aedat2);
  EXPECT_EQ(detect_format_by_content(std::string_view("\x89HDF\r\n\x1a\n\0\0", 10)), Format::hdf5);
  EXPECT_EQ(detect_format_by_content("MATLAB 5.0 MAT-file, Platform: PCWIN64"), Format::mat);
  EXPECT_EQ(detect_format_by_content("% date 2020\n% evt 3.0\n\x01\x02"), Format::evt3);
  EXPECT_EQ(detect_format_by_content("% Date 2020\n% EVT 2.0\n"), Format::evt2);
  EXPECT_EQ(detect_format_by_content("% format EVT3;height=720;width=1280\n% end\n"), Format::evt3);
  EXPECT_EQ(detect_format_by_content("% Data file containing Event2d events\n% Version 2\n\x00\x08"), Format::dat);
  EXPECT_EQ(detect_format_by_content("# comment\n0.000001 3 4 1\n"), Format::text);
  EXPECT_EQ(detect_format_by_content("t,x,y,p\n12,3,4,1\n"), Format::csv);
  EXPECT_EQ(detect_format_by_content(std::string_view("\x01\x00\x02\xff", 4)), Format::unknown);
}

TEST(FormatDetection, ByExtensionForHeaderlessFiles) {
  EXPECT_EQ(detect_format_by_extension("x/libcaer_rollover.libcaer-payload.bin"), Format::libcaer);
  EXPECT_EQ(detect_format_by_extension("test_data_evt3_trigger.evt3-payload.bin"), Format::evt3);
  EXPECT_EQ(detect_format_by_extension("a.AEDAT4"), Format::aedat4);
  EXPECT_EQ(detect_format_by_extension("a.h5"), Format::hdf5);
  EXPECT_EQ(detect_format_by_extension("a.bin"), Format::unknown);
}

TEST(FormatDetection, NamesRoundTrip) {
  for (Format f : readable_formats()) EXPECT_EQ(parse_format(format_name(f)), f);
  EXPECT_FALSE(parse_format("aedat5").has_value());
  EXPECT_FALSE(can_write(Format::aedat3));
  EXPECT_FALSE(can_write(Format::evt3));
  EXPECT_FALSE(can_write(Format::libcaer));
  EXPECT_EQ(writable_formats().size(), 8u);
}

}  // namespace
}  // namespace evd
