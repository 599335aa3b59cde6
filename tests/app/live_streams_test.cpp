// The programs on live streams (issue 16): a filter between two pipes, a replay served on the
// network and filtered by one client or two, and SIGINT in the middle of a live stream. Each
// compares the decisions with those of the same recording filtered file to file.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include <evdenoise/reader.hpp>

#include "tests/support.hpp"

namespace evd::test {
namespace {

const std::string kCli = EVD_CLI_PATH;

// The recordings to replay: a generated one always, and the DAVIS346 demo when ../shared has it.
std::vector<std::string> recordings(const ScratchDir& dir) {
  std::vector<std::string> out = {dir.file("generated.aedat4")};
  EXPECT_EQ(run_cli("generate " + out[0] + " --duration 1"), 0);
  if (const std::string demo = shared_data("emlb-demo-davis346/demo-01.aedat4"); !demo.empty()) out.push_back(demo);
  return out;
}

// The file-to-file run: its decisions file.
std::string decisions_of_file_run(const ScratchDir& dir, const std::string& recording) {
  const std::string decisions = dir.file("file-run.decisions");
  EXPECT_EQ(run_cli("filter '" + recording + "' " + dir.file("file-run.txt") + " --decisions " + decisions), 0);
  return read_bytes(decisions);
}

// Compares without printing megabytes: sizes, and the first line that differs.
void expect_same_text(const std::string& got, const std::string& want) {
  if (got == want) return;
  std::size_t at = 0;
  while (at < got.size() && at < want.size() && got[at] == want[at]) ++at;
  const std::size_t line_start = want.rfind('\n', at == 0 ? 0 : at - 1);
  const std::size_t from = line_start == std::string::npos ? 0 : line_start + 1;
  ADD_FAILURE() << got.size() << " bytes against " << want.size() << "; first difference at byte " << at << ", in the line\n"
                << want.substr(from, want.find('\n', from) - from) << "\ngot\n" << got.substr(from, got.find('\n', from) - from);
}

// A live source is decided under the block policy here, so that its decisions can equal the file
// run's; the default for live sources, shed, is tested in the pipeline's tests.

// Starts `command` in the background with its stderr in `log`, and waits until the log says
// the server listens.
std::string serve(const std::string& command, const std::string& log) {
  return command + " 2> " + log + " > /dev/null & server=$!; for i in $(seq 200); do grep -q serving " + log +
         " && break; sleep 0.05; done; ";
}

TEST(LiveStreams, AFilterBetweenTwoPipesDecidesAsTheFileRunDoes) {
  ScratchDir dir;
  for (const std::string& recording : recordings(dir)) {
    SCOPED_TRACE(recording);
    const std::string file_decisions = decisions_of_file_run(dir, recording);
    ASSERT_GT(file_decisions.size(), 1000u);
    const std::string piped = dir.file("piped.decisions");
    std::string kept;
    ASSERT_EQ(run_command("cat '" + recording + "' | " + kCli + " filter - - --format aedat4 --to text --decisions " + piped +
                              " 2>/dev/null",
                          &kept),
              0);
    expect_same_text(read_bytes(piped), file_decisions);
    expect_same_text(kept, read_bytes(dir.file("file-run.txt")));
  }
}

// --lock-memory changes no decision and says what it did: locked, or why not (a sanitizer build,
// or a system that refuses), and the run goes on either way.
TEST(LiveStreams, LockingTheMemoryChangesNoDecisionAndSaysWhatItDid) {
  ScratchDir dir;
  const std::string recording = recordings(dir).front();
  const std::string file_decisions = decisions_of_file_run(dir, recording);
  std::string summary;
  ASSERT_EQ(run_cli("filter " + recording + " " + dir.file("locked.txt") + " --lock-memory --decisions " + dir.file("locked.decisions"), &summary), 0);
  expect_same_text(read_bytes(dir.file("locked.decisions")), file_decisions);
  const std::size_t at = summary.find("memory      ");
  ASSERT_NE(at, std::string::npos) << summary;
  const std::string said = summary.substr(at + 12, summary.find('\n', at) - at - 12);
  EXPECT_TRUE(said == "locked" || said.rfind("not locked", 0) == 0) << said;
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  EXPECT_EQ(said, "not locked (a sanitizer build)");
#endif
}

// A paced bench run watches every CPU for the times the whole program was not run, so that its
// shedding can be told from the machine's stalls: stopped for 300 ms by another process (SIGSTOP,
// then SIGCONT), the run shows that gap on every CPU it watched.
TEST(LiveStreams, BenchSeesTheTimesTheProgramWasNotRun) {
  ScratchDir dir;
  const std::string recording = recordings(dir).front();
  const std::string json = dir.file("bench.json"), said = dir.file("bench.txt");
  const std::string bench = kCli + " bench '" + recording + "' --rate 100000 --seconds 4 --overload shed --json " + json +
                            " --histogram " + dir.file("latency.png") + " >" + said + " 2>/dev/null";
  // Stopped once the paced run has begun (its table's header is out), for 300 ms.
  ASSERT_EQ(run_command(bench + " & pid=$!; while ! grep -q '^| load' " + said + " 2>/dev/null; do sleep 0.02; done; sleep 0.5; kill -STOP $pid; sleep 0.3; kill -CONT $pid; wait $pid"), 0)
      << read_bytes(said);
  const auto out = nlohmann::json::parse(read_bytes(json));
  const auto& run = out.at("paced").at(0);
  ASSERT_GE(run.at("cpus_watched").get<int>(), 1);
  std::set<int> stopped_on;
  for (const auto& gap : run.at("cpu_gaps"))
    if (gap.at("ms").get<double>() >= 200) stopped_on.insert(gap.at("cpu").get<int>());
  EXPECT_EQ(stopped_on.size(), run.at("cpus_watched").get<std::size_t>()) << run.at("cpu_gaps").dump();
  // The seconds with shedding are those in which the per-second count grew (the last against the total).
  const auto so_far = run.at("shed_and_dropped_by_second").get<std::vector<std::uint64_t>>();
  const std::uint64_t total = run.at("shed").get<std::uint64_t>() + run.at("dropped").get<std::uint64_t>();
  std::size_t shedding = 0;
  for (std::size_t k = 0; k < so_far.size(); ++k) shedding += (k + 1 < so_far.size() ? so_far[k + 1] : total) > so_far[k];
  EXPECT_EQ(run.at("seconds_shedding").get<std::size_t>(), shedding);
  EXPECT_LE(run.at("seconds_shedding_with_cpu_gap").get<std::size_t>(), shedding);
  EXPECT_NE(read_bytes(said).find("CPU gaps > 10 ms"), std::string::npos);  // half the default budget
}

// The bench writes its JSON only when asked (nothing is left in the working directory otherwise),
// and a results path it cannot write fails at once, naming it, before any run.
TEST(Bench, WritesItsJsonOnlyWhenAskedAndRefusesAPathItCannotWrite) {
  ScratchDir dir;
  const std::string recording = recordings(dir).front();
  const std::string quick = " bench '" + recording + "' --modes batch --thread-counts 1 --repeat 1 --events 20000";
  ASSERT_EQ(run_command("cd " + dir.file("") + " && " + kCli + quick + " >/dev/null 2>&1"), 0);
  EXPECT_FALSE(std::filesystem::exists(dir.file("bench.json")));
  const std::string json = dir.file("results.json");
  ASSERT_EQ(run_cli(quick.substr(1) + " --json " + json), 0);
  EXPECT_EQ(nlohmann::json::parse(read_bytes(json)).at("results").size(), 1u);
  std::string said;
  const std::string unwritable = dir.file("no-such-dir/results.json");
  EXPECT_NE(run_command(kCli + quick + " --json " + unwritable + " 2>&1", &said), 0);
  EXPECT_NE(said.find(unwritable + ": cannot write"), std::string::npos) << said;
  EXPECT_EQ(said.find("| batch"), std::string::npos) << "it ran before failing:\n" << said;
}

// Every format that streams goes through a pipe both ways and reads back as the file it came from.
TEST(LiveStreams, EveryStreamableFormatGoesThroughAPipe) {
  ScratchDir dir;
  const std::string recording = recordings(dir)[0];
  ASSERT_EQ(run_cli("convert " + recording + " " + dir.file("reference.txt")), 0);
  for (const char* format : {"text", "csv", "aedat2", "aedat4", "evt2", "dat"}) {
    SCOPED_TRACE(format);
    const std::string back = dir.file(std::string("back-") + format + ".txt");
    ASSERT_EQ(run_command(kCli + " convert " + recording + " - --to " + format + " 2>/dev/null | " + kCli + " convert - " + back +
                          " --format " + format + " --geometry 346x260 2>/dev/null"),
              0);
    expect_same_text(read_bytes(back), read_bytes(dir.file("reference.txt")));
  }
}

TEST(LiveStreams, AReplayServedOnTheNetworkIsDecidedAsTheFileIs) {
  ScratchDir dir;
  for (const std::string& recording : recordings(dir)) {
    SCOPED_TRACE(recording);
    const std::string file_decisions = decisions_of_file_run(dir, recording);
    const std::string url = "127.0.0.1:" + std::to_string(free_port());
    const std::string script = serve(kCli + " convert '" + recording + "' tcp-listen://" + url + " --realtime 4", dir.file("server.log")) +
                               kCli + " filter tcp://" + url + " " + dir.file("net.aedat4") + " --overload block --decisions " +
                               dir.file("net.decisions") + " 2>/dev/null; status=$?; wait $server; exit $((status + $?))";
    ASSERT_EQ(run_command("bash -c '" + script + "'"), 0) << read_bytes(dir.file("server.log"));
    expect_same_text(read_bytes(dir.file("net.decisions")), file_decisions);
  }
}

TEST(LiveStreams, TwoClientsOfOneServerEachDecideAsTheFileRunDoes) {
  ScratchDir dir;
  const std::string recording = recordings(dir)[0];
  const std::string file_decisions = decisions_of_file_run(dir, recording);
  const std::string url = "127.0.0.1:" + std::to_string(free_port());
  std::string script = serve(kCli + " convert " + recording + " tcp-listen://" + url + " --realtime 4 --wait-clients 2",
                             dir.file("server.log"));
  for (const char* client : {"a", "b"})
    script += kCli + " filter tcp://" + url + " " + dir.file(std::string(client) + ".txt") + " --overload block --decisions " +
              dir.file(std::string(client) + ".decisions") + " 2>/dev/null & ";
  script += "wait";
  ASSERT_EQ(run_command("bash -c '" + script + "'"), 0) << read_bytes(dir.file("server.log"));
  expect_same_text(read_bytes(dir.file("a.decisions")), file_decisions);
  expect_same_text(read_bytes(dir.file("b.decisions")), file_decisions);
}

// SIGINT in the middle of a live stream: the filter stops reading, decides what it has, and closes
// its outputs complete: the AEDAT 4.0 file reads back whole (with its table), and holds exactly
// the events the decisions file marks kept. The server stops on SIGTERM the same way.
TEST(LiveStreams, SigintEndsAFilterWithItsOutputsComplete) {
  ScratchDir dir;
  const std::string recording = dir.file("long.aedat4");
  ASSERT_EQ(run_cli("generate " + recording + " --duration 4"), 0);
  const std::string url = "127.0.0.1:" + std::to_string(free_port());
  const std::string out = dir.file("kept.aedat4"), decisions = dir.file("kept.decisions");
  const std::string script =
      serve(kCli + " convert " + recording + " tcp-listen://" + url + " --realtime", dir.file("server.log")) + kCli +
      " filter tcp://" + url + " " + out + " --decisions " + decisions + " 2> " + dir.file("client.log") +
      " > /dev/null & client=$!; sleep 1.5; kill -INT $client; wait $client; client_status=$?; kill -TERM $server; "
      "wait $server; exit $((client_status * 16 + $?))";
  ASSERT_EQ(run_command("bash -c '" + script + "'"), 0) << read_bytes(dir.file("client.log")) << read_bytes(dir.file("server.log"));
  EXPECT_NE(read_bytes(dir.file("client.log")).find("stopped by a signal"), std::string::npos);
  const EventChunk kept = read_all(out);
  const EventChunk all = read_all(recording);
  std::size_t lines = 0, kept_lines = 0;
  const std::string text = read_bytes(decisions);
  for (std::size_t at = text.find('\n') + 1; at < text.size(); at = text.find('\n', at) + 1) {
    ++lines;
    const std::size_t end = text.find('\n', at);
    const std::string line = text.substr(at, end - at);
    // "t x y p keep score": keep is the fifth field.
    std::size_t field = 0, i = 0;
    for (; i < line.size() && field < 4; ++i)
      if (line[i] == ' ') ++field;
    kept_lines += line[i] == '1';
  }
  EXPECT_GT(lines, 1000u) << "it ran for a while before the signal";
  EXPECT_LT(lines, all.size()) << "the signal came before the stream's end";
  EXPECT_EQ(kept.size(), kept_lines);
}

}  // namespace
}  // namespace evd::test
