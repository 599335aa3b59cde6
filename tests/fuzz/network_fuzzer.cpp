// libFuzzer target for the DV network stream's framing (docs/network-protocol.md): each input is
// what a server sends, from a loopback socket, to the tcp:// reader; it must either read or fail
// with FormatError. Crashes, sanitizer reports, hangs and other exceptions are bugs.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>
#include <string>
#include <thread>

#include <evdenoise/reader.hpp>

namespace {

int listening_socket(int& port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 || ::listen(fd, 4) != 0) return -1;
  socklen_t n = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
  port = ntohs(a.sin_port);
  return fd;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static int port = 0;
  static const int server = listening_socket(port);
  if (server < 0) return 0;
  // The sender writes the input and closes; the reader sees it arrive as a stream.
  std::thread sender([&] {
    const int client = ::accept(server, nullptr, nullptr);
    if (client < 0) return;
    for (std::size_t sent = 0; sent < size;) {
      const ssize_t n = ::send(client, data + sent, size - sent, MSG_NOSIGNAL);
      if (n <= 0) break;
      sent += static_cast<std::size_t>(n);
    }
    ::close(client);
  });
  evd::ReaderOptions options;
  options.buffer_bytes = 4096;
  try {
    auto reader = evd::open_reader("tcp://127.0.0.1:" + std::to_string(port), options);
    evd::EventChunk chunk;
    while (reader->read(chunk, 4096)) {
    }
  } catch (const evd::FormatError&) {
  }
  sender.join();
  return 0;
}
