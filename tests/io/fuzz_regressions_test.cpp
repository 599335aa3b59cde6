// Inputs the fuzzers once crashed a reader with (tests/fuzz/regressions/, named
// <format>-<what>.<ext>): each must now read, or fail with FormatError, under the sanitizers.
#include <gtest/gtest.h>

#include <filesystem>

#include <evdenoise/reader.hpp>

namespace evd {
namespace {

TEST(FuzzRegressions, EveryInputReadsOrFailsCleanly) {
  const std::filesystem::path dir = std::filesystem::path(EVD_SOURCE_DIR) / "tests/fuzz/regressions";
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const auto format = parse_format(name.substr(0, name.find('-')));
    ASSERT_TRUE(format.has_value()) << name << " does not start with a format name";
    ReaderOptions o;
    o.format = *format;
    o.geometry = {1280, 720};
    try {
      auto reader = open_reader(entry.path().string(), o);
      EventChunk c;
      while (reader->read(c)) {
      }
    } catch (const FormatError&) {
    }
    ++files;
  }
  EXPECT_GT(files, 0u);
}

}  // namespace
}  // namespace evd
