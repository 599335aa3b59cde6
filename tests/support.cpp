#include "tests/support.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

namespace evd::test {

std::string shared_data(const std::string& relative) {
  const char* env = std::getenv("EVD_SHARED_DATA");
  const std::filesystem::path root = env && *env ? env : EVD_SHARED_DATA_DIR;
  const auto path = root / relative;
  return std::filesystem::exists(path) ? path.string() : std::string();
}

std::string shared_file(const std::string& relative) {
  const char* env = std::getenv("EVD_SHARED");
  const std::filesystem::path root = env && *env ? env : std::filesystem::path(EVD_SHARED_DATA_DIR).parent_path();
  const auto path = root / relative;
  return std::filesystem::exists(path) ? path.string() : std::string();
}

ScratchDir::ScratchDir() {
  static int counter = 0;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "scratch";
  for (auto& c : name)
    if (c == '/') c = '_';
  path_ = std::filesystem::temp_directory_path() / ("evd-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" + name);
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

EventChunk random_stream(const Geometry& g, std::size_t n, std::int64_t t0, std::uint64_t seed, bool labels) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> xd(0, g.width - 1), yd(0, g.height - 1), bit(0, 1), gap(0, 3000);
  EventChunk c;
  std::int64_t t = t0;
  const int corners[4][2] = {{0, 0}, {g.width - 1, 0}, {0, g.height - 1}, {g.width - 1, g.height - 1}};
  for (std::size_t i = 0; i < n; ++i) {
    Event e;
    t += gap(rng) < 500 ? 0 : gap(rng);  // runs of equal timestamps too
    e.t = t;
    if (i < 4) {
      e.x = static_cast<std::int16_t>(corners[i][0]);
      e.y = static_cast<std::int16_t>(corners[i][1]);
    } else {
      e.x = static_cast<std::int16_t>(xd(rng));
      e.y = static_cast<std::int16_t>(yd(rng));
    }
    e.p = static_cast<std::uint8_t>(bit(rng));
    c.events.push_back(e);
    if (labels) c.labels.push_back(static_cast<std::uint8_t>(bit(rng)));
  }
  return c;
}

std::string write_events(const std::string& path, const EventChunk& events, const Geometry& g, Aedat4Compression compression) {
  WriterOptions wo;
  wo.geometry = g;
  wo.aedat4_compression = compression;
  auto writer = open_writer(path, wo);
  writer->write(events);
  writer->close();
  return read_bytes(path);
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  ::close(fd);
  return ntohs(a.sin_port);
}

int run_command(const std::string& command, std::string* output) {
  int status = 0;
  if (!output) {
    status = std::system((command + " > /dev/null").c_str());
  } else {
    std::FILE* pipe = popen(command.c_str(), "r");
    if (!pipe) return -1;
    output->clear();
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) output->append(buf, n);
    status = pclose(pipe);
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int run_cli(const std::string& args, std::string* output) { return run_command(std::string(EVD_CLI_PATH) + " " + args + " 2>/dev/null", output); }

GraphSamples two_tag_samples() {
  GraphSamples s;
  s.scenes = {{"a1.h5", "5lux"}, {"a2.h5", "5lux"}, {"b.h5", "shot10hz"}};
  s.scene = {0, 1, 2, 1, 0, 2};
  s.split = {0, 0, 0, 0, 1, 1};
  s.nodes.assign(6, 1);
  return s;
}

GraphBatch random_graph_batch(int n_max, std::size_t n, std::uint64_t seed, std::size_t windows, int max_count) {
  std::mt19937_64 rng(seed), stream_rng(seed + 1);
  std::uniform_real_distribution<float> f(0.05f, 0.95f), rate(0.f, 40.f);
  std::uniform_int_distribution<int> nodes(1, n_max), count(0, max_count);
  GraphBatch b;
  b.reset(n_max, n, windows);
  b.size = n;
  for (std::size_t e = 0; e < n; ++e) {
    b.nodes[e] = static_cast<std::uint8_t>(nodes(rng));
    b.noise_rate[e] = rate(rng);
    b.event_rate[e] = rate(stream_rng);
    b.activity_own[e] = rate(stream_rng);
    b.activity_around[e] = rate(stream_rng);
    for (std::size_t d = 0; d < windows; ++d) b.support_counts[d * b.capacity + e] = static_cast<std::uint8_t>(count(rng));
    for (int j = 0; j < b.nodes[e]; ++j) {
      b.x(j, e) = f(rng);
      b.y(j, e) = f(rng);
      b.t(j, e) = f(rng);
      b.p(j, e) = static_cast<float>(rng() & 1);
    }
  }
  return b;
}

}  // namespace evd::test
