// The programs' promises: evdenoise starts without the lab's libraries (its lab commands and the
// trainer are programs of their own that it hands them to), says plainly when one of those is not
// beside it, and a program that embeds
// the library, in this build or as a project of its own against the installed package, links
// none of the lab's heavy libraries.
#include <gtest/gtest.h>

#include <algorithm>
#include <initializer_list>
#include <filesystem>
#include <string>

#include <evdenoise/denoiser.hpp>
#include <evdenoise/reader.hpp>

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

TEST(Programs, EvdenoiseLinksNoneOfTheLabsLibraries) {
  expect_links_none_of(EVD_CLI_PATH, {"libopencv", "libcairo", "libtorch", "libc10", "libhdf5", "libmatio"});
}

// HDF5 and MAT files are read by the HDF5 component, which the core loads only when it meets one;
// when that component is missing, the error names the file, the component and where it looked.
TEST(Programs, HdfFilesLoadTheHdf5ComponentWhenMetAndOnlyThen) {
  ScratchDir dir;
  const Geometry g{64, 48};
  const EventChunk stream = random_stream(g, 500, 0, 5, false);
  const std::string h5 = dir.file("a.h5"), aedat4 = dir.file("a.aedat4");
  write_events(h5, stream, g);
  write_events(aedat4, stream, g);
  std::string said;
  ASSERT_EQ(run_command(std::string(EVD_CLI_PATH) + " info '" + h5 + "' 2>&1", &said), 0) << said;
  EXPECT_NE(said.find("events          500"), std::string::npos) << said;

  const std::string missing = "EVDENOISE_HDF5_COMPONENT='" + dir.file("nowhere.so") + "' ";
  ASSERT_EQ(run_command(missing + EVD_CLI_PATH + " info '" + aedat4 + "' 2>&1", &said), 0) << said;
  EXPECT_EQ(run_command(missing + EVD_CLI_PATH + " info '" + h5 + "' 2>&1", &said), 2) << said;
  for (const std::string& named : {h5, std::string("libevdenoise_hdf5.so"), dir.file("nowhere.so")})
    EXPECT_NE(said.find(named), std::string::npos) << named << " not in: " << said;
}

// Every command of the lab's program answers through the front one, with its own options.
TEST(Programs, TheLabsCommandsRunThroughEvdenoise) {
  for (const char* command : {"render", "simulate", "label", "dataset", "eval", "model"}) {
    std::string help;
    EXPECT_EQ(run_cli(std::string(command) + " --help", &help), 0) << command << ": " << help;
    EXPECT_NE(help.find("Usage: evdenoise " + std::string(command)), std::string::npos) << help;
  }
}

#ifdef EVD_EMBEDDING_EXAMPLE_PATH
// evdenoise::evdenoise is the library a program embeds: the lab's libraries stay out of it, and
// HDF5 with them until a file needs it.
TEST(Programs, AnEmbeddingProgramLinksNoneOfTheLabsLibrariesNorHdf5) {
  expect_links_none_of(EVD_EMBEDDING_EXAMPLE_PATH, {"libopencv", "libcairo", "libtorch", "libc10", "libhdf5", "libmatio"});
}
#endif

// What a user does with the package: `cmake --install`, then a project of its own (examples/, on
// its own) with find_package(evdenoise), against the shared and the static library; its program
// denoises a recording with the shipped model exactly as the pipeline does here.
TEST(Programs, AProjectOfItsOwnBuildsAgainstTheInstalledPackageAndDenoises) {
  ScratchDir dir;
  const std::string prefix = dir.file("prefix");
  std::string log;
  ASSERT_EQ(run_command("cmake --install '" EVD_BINARY_DIR "' --prefix '" + prefix + "' 2>&1", &log), 0) << log;
  for (const char* installed : {"include/evdenoise/denoiser.hpp", "lib/cmake/evdenoise/evdenoiseConfig.cmake", "lib/pkgconfig/evdenoise.pc",
                                "lib/libevdenoise.a", "lib/evdenoise/libevdenoise_hdf5.so", "share/evdenoise/models/default.safetensors",
                                "bin/evdenoise", "bin/evdenoise-lab"})
    EXPECT_TRUE(std::filesystem::exists(prefix + "/" + installed)) << installed;

  const Geometry g{64, 48};
  const EventChunk stream = random_stream(g, 20000, 0, 3, false);
  const std::string in = dir.file("in.aedat4");
  write_events(in, stream, g);
  Denoiser reference(load_model(EVD_SOURCE_DIR "/data/models/default.safetensors"), {.geometry = g});
  std::vector<Decision> decisions;
  reference.push(stream.events);
  reference.flush();
  reference.pull(decisions);
  const auto kept = std::count_if(decisions.begin(), decisions.end(), [](const Decision& d) { return d.keep; });

  const std::string sanitize = EVD_SANITIZE;
  const std::string flags = sanitize.empty() ? "" : " -DCMAKE_CXX_FLAGS=-fsanitize=" + sanitize + " -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=" + sanitize;
  for (const bool link_static : {false, true}) {
    SCOPED_TRACE(link_static ? "static" : "shared");
    const std::string build = dir.file(link_static ? "build-static" : "build-shared");
    ASSERT_EQ(run_command("cmake -S '" EVD_SOURCE_DIR "/examples' -B '" + build + "' -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER='" EVD_CXX_COMPILER
                              "' -DCMAKE_PREFIX_PATH='" + prefix + "' -DEVD_EXAMPLES_STATIC=" + (link_static ? "ON" : "OFF") + flags + " 2>&1", &log), 0) << log;
    ASSERT_EQ(run_command("cmake --build '" + build + "' --target denoise_file 2>&1", &log), 0) << log;
    const std::string out = dir.file(link_static ? "static.aedat4" : "shared.aedat4");
    std::string said;
    ASSERT_EQ(run_command("'" + build + "/denoise_file' '" + in + "' '" + out + "' 2>&1", &said), 0) << said;
    EXPECT_EQ(said, "20000 events in, " + std::to_string(kept) + " kept\n");
    std::size_t written = 0;
    const auto reader = open_reader(out);
    for (EventChunk chunk; reader->read(chunk);) written += chunk.events.size();
    EXPECT_EQ(static_cast<std::ptrdiff_t>(written), kept);

    std::string linked;
    ASSERT_EQ(run_command("ldd '" + build + "/denoise_file' 2>&1", &linked), 0) << linked;
    if (link_static) EXPECT_EQ(linked.find("libevdenoise"), std::string::npos) << linked;
    else EXPECT_NE(linked.find(prefix + "/lib/libevdenoise.so"), std::string::npos) << linked;
    expect_links_none_of(build + "/denoise_file", {"libopencv", "libcairo", "libtorch", "libc10", "libhdf5", "libmatio"});
  }
}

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

TEST(Programs, EvalWithoutTheLabBesideItSaysWhatIsMissing) {
  ScratchDir dir;
  const std::filesystem::path alone = dir.file("evdenoise");
  std::filesystem::copy_file(EVD_CLI_PATH, alone);
  std::string said;
  EXPECT_EQ(run_command("'" + alone.string() + "' eval x.h5 2>&1", &said), 1);
  EXPECT_NE(said.find((alone.parent_path() / "evdenoise-lab").string() + " does not exist"), std::string::npos) << said;
}

TEST(Programs, HelpListsTheCommandsOfEveryProgram) {
  std::string help;
  ASSERT_EQ(run_cli("--help", &help), 0);
  for (const char* listed : {"info", "filter", "bench", "eval", "evdenoise-lab", "train", "evdenoise-train"})
    EXPECT_NE(help.find(listed), std::string::npos) << listed << " not in\n" << help;
}

}  // namespace
}  // namespace evd::test
