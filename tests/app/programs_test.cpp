// The programs' promises: evdenoise starts without libtorch (the trainer is a program of its own),
// `evdenoise train` says plainly when that program is not beside it, and a program that embeds
// the library links none of the lab's heavy libraries.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "tests/support.hpp"

namespace evd::test {
namespace {

std::string output_of(const std::string& command, int* status) {
  std::string out;
  std::FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int raw = pclose(pipe);
  *status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  return out;
}

TEST(Programs, EvdenoiseLinksNoLibtorch) {
  int status = -1;
  const std::string libraries = output_of("ldd '" EVD_CLI_PATH "' 2>&1", &status);
  ASSERT_EQ(status, 0) << libraries;
  EXPECT_NE(libraries.find("libc.so"), std::string::npos) << libraries;  // ldd did list them
  EXPECT_EQ(libraries.find("libtorch"), std::string::npos) << libraries;
  EXPECT_EQ(libraries.find("libc10"), std::string::npos) << libraries;
}

#ifdef EVD_EMBEDDING_EXAMPLE_PATH
// evdenoise::evdenoise is the library a program embeds: the lab's libraries stay out of it.
TEST(Programs, AnEmbeddingProgramLinksNoOpenCvCairoOrLibtorch) {
  int status = -1;
  const std::string libraries = output_of("ldd '" EVD_EMBEDDING_EXAMPLE_PATH "' 2>&1", &status);
  ASSERT_EQ(status, 0) << libraries;
  EXPECT_NE(libraries.find("libc.so"), std::string::npos) << libraries;
  for (const char* lab : {"libopencv", "libcairo", "libtorch", "libc10"}) EXPECT_EQ(libraries.find(lab), std::string::npos) << lab << " in\n" << libraries;
}
#endif

TEST(Programs, TrainWithoutTheTrainerBesideItSaysWhatIsMissing) {
  ScratchDir dir;
  const std::filesystem::path alone = dir.file("evdenoise");
  std::error_code linked;
  std::filesystem::create_hard_link(EVD_CLI_PATH, alone, linked);
  if (linked) std::filesystem::copy_file(EVD_CLI_PATH, alone);
  int status = -1;
  const std::string said = output_of("'" + alone.string() + "' -v train --help 2>&1", &status);
  EXPECT_EQ(status, 1);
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
