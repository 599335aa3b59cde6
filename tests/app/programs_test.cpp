// The programs' promises: evdenoise starts without libtorch (the trainer is a program of its own),
// `evdenoise train` says plainly when that program is not beside it, and a program that embeds
// the library links none of the lab's heavy libraries.
#include <gtest/gtest.h>

#include <initializer_list>
#include <filesystem>
#include <string>

#include "tests/support.hpp"

namespace evd::test {
namespace {

// Fails the test if `program` links any of `libraries` (ldd lists them, recursively).
void expect_links_none_of(const std::string& program, std::initializer_list<const char*> libraries) {
  std::string linked;
  ASSERT_EQ(run_command("ldd '" + program + "' 2>&1", &linked), 0) << linked;
  EXPECT_NE(linked.find("libc.so"), std::string::npos) << linked;  // ldd did list them
  for (const char* library : libraries) EXPECT_EQ(linked.find(library), std::string::npos) << library << " in\n" << linked;
}

TEST(Programs, EvdenoiseLinksNoLibtorch) { expect_links_none_of(EVD_CLI_PATH, {"libtorch", "libc10"}); }

#ifdef EVD_EMBEDDING_EXAMPLE_PATH
// evdenoise::evdenoise is the library a program embeds: the lab's libraries stay out of it.
TEST(Programs, AnEmbeddingProgramLinksNoOpenCvCairoOrLibtorch) {
  expect_links_none_of(EVD_EMBEDDING_EXAMPLE_PATH, {"libopencv", "libcairo", "libtorch", "libc10"});
}
#endif

TEST(Programs, TrainWithoutTheTrainerBesideItSaysWhatIsMissing) {
  ScratchDir dir;
  const std::filesystem::path alone = dir.file("evdenoise");
  std::error_code linked;
  std::filesystem::create_hard_link(EVD_CLI_PATH, alone, linked);
  if (linked) std::filesystem::copy_file(EVD_CLI_PATH, alone);
  std::string said;
  EXPECT_EQ(run_command("'" + alone.string() + "' -v train --help 2>&1", &said), 1);
  EXPECT_NE(said.find((alone.parent_path() / "evdenoise-train").string() + " does not exist"), std::string::npos) << said;
  EXPECT_NE(said.find("libtorch"), std::string::npos) << said;
}

TEST(Programs, HelpListsTheTrainCommand) {
  std::string help;
  ASSERT_EQ(run_cli("--help", &help), 0);
  EXPECT_NE(help.find("train"), std::string::npos) << help;
  EXPECT_NE(help.find("evdenoise-train"), std::string::npos) << help;
}

}  // namespace
}  // namespace evd::test
