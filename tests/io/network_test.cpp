// The DV network stream (docs/network-protocol.md): the reader against byte streams built by hand
// from that description, the server against the reader, with several clients and a stalled one;
// and pipes. Sockets are on 127.0.0.1.
#include <gtest/gtest.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>

#include "io/detail/socket.hpp"
#include "tests/support.hpp"

namespace evd::test {
namespace {

using Bytes = std::vector<std::uint8_t>;

void put32(Bytes& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void put16(Bytes& b, std::uint16_t v) {
  b.push_back(static_cast<std::uint8_t>(v));
  b.push_back(static_cast<std::uint8_t>(v >> 8));
}
void put64(Bytes& b, std::uint64_t v) {
  put32(b, static_cast<std::uint32_t>(v));
  put32(b, static_cast<std::uint32_t>(v >> 32));
}

// The IOHeader message laid out as docs/network-protocol.md §2 shows it (size prefix, root offset,
// "IOHE", vtable at 18, table at 28, the string at 48), with `xml` as the infoNode.
Bytes io_header(const std::string& xml) {
  Bytes b;
  const std::size_t string_end = 48 + 4 + xml.size() + 1;
  const std::size_t total = (string_end + 3) / 4 * 4;
  put32(b, static_cast<std::uint32_t>(total - 4));
  put32(b, 0x18);
  for (char c : std::string("IOHE")) b.push_back(static_cast<std::uint8_t>(c));
  for (int i = 0; i < 6; ++i) b.push_back(0);
  for (std::uint16_t v : {0x0a, 0x14, 0x04, 0x0c, 0x08}) put16(b, v);  // vtable
  put32(b, 0x0a);                                                      // table: soffset to the vtable
  put32(b, 0);                                                         // compression NONE
  put32(b, 0x0c);                                                      // to the string at 48
  put64(b, ~std::uint64_t{0});                                         // dataTablePosition -1
  put32(b, static_cast<std::uint32_t>(xml.size()));
  for (char c : xml) b.push_back(static_cast<std::uint8_t>(c));
  while (b.size() < total) b.push_back(0);
  return b;
}

std::string info_xml(int width, int height) {
  return "<dv version=\"2.0\">\n    <node name=\"outInfo\" path=\"/outInfo/\">\n"
         "        <node name=\"0\" path=\"/outInfo/0/\">\n"
         "            <attr key=\"compression\" type=\"string\">NONE</attr>\n"
         "            <attr key=\"originalModuleName\" type=\"string\">dv-processing</attr>\n"
         "            <attr key=\"originalOutputName\" type=\"string\">events</attr>\n"
         "            <attr key=\"typeIdentifier\" type=\"string\">EVTS</attr>\n"
         "            <node name=\"info\" path=\"/outInfo/0/info/\">\n"
         "                <attr key=\"sizeX\" type=\"int\">" + std::to_string(width) + "</attr>\n"
         "                <attr key=\"sizeY\" type=\"int\">" + std::to_string(height) + "</attr>\n"
         "                <attr key=\"source\" type=\"string\">DVXplorer_X</attr>\n"
         "            </node>\n        </node>\n    </node>\n</dv>\n";
}

// One uncompressed EventPacket message as §3 lays it out: the 8-byte PacketHeader, then the
// size-prefixed "EVTS" buffer with its vtable at 14, table at 20 and the vector at 28.
Bytes event_packet(const std::vector<Event>& events, std::int32_t stream_id = 0) {
  Bytes p;
  put32(p, 0);  // inner length, set below
  put32(p, 0x10);
  for (char c : std::string("EVTS")) p.push_back(static_cast<std::uint8_t>(c));
  put16(p, 0);
  for (std::uint16_t v : {0x06, 0x08, 0x04}) put16(p, v);
  put32(p, 0x06);
  put32(p, 0x04);
  put32(p, static_cast<std::uint32_t>(events.size()));
  for (const Event& e : events) {
    put64(p, static_cast<std::uint64_t>(e.t));
    put16(p, static_cast<std::uint16_t>(e.x));
    put16(p, static_cast<std::uint16_t>(e.y));
    p.push_back(e.p);
    for (int i = 0; i < 3; ++i) p.push_back(0);
  }
  const auto inner = static_cast<std::uint32_t>(p.size() - 4);
  std::memcpy(p.data(), &inner, 4);
  Bytes message;
  put32(message, static_cast<std::uint32_t>(stream_id));
  put32(message, static_cast<std::uint32_t>(p.size()));
  message.insert(message.end(), p.begin(), p.end());
  return message;
}

Event event(std::int64_t t, int x, int y, int p) {
  Event e;
  e.t = t;
  e.x = static_cast<std::int16_t>(x);
  e.y = static_cast<std::int16_t>(y);
  e.p = static_cast<std::uint8_t>(p);
  return e;
}

// A server on a free port of 127.0.0.1 that sends each of `streams` to the next client to connect
// and closes that connection.
class ByteServer {
 public:
  explicit ByteServer(Bytes bytes) : ByteServer(std::vector<Bytes>{std::move(bytes)}) {}
  explicit ByteServer(std::vector<Bytes> streams) : streams_(std::move(streams)) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    EXPECT_EQ(::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
    EXPECT_EQ(::listen(fd_, 1), 0);
    socklen_t n = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &n);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] {
      for (const Bytes& bytes : streams_) {
        const int c = ::accept(fd_, nullptr, nullptr);
        if (c < 0) return;
        std::size_t sent = 0;
        while (sent < bytes.size()) {
          const ssize_t k = ::send(c, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
          if (k <= 0) break;
          sent += static_cast<std::size_t>(k);
        }
        ::close(c);
      }
    });
  }
  ~ByteServer() {
    thread_.join();
    ::close(fd_);
  }
  std::string url() const { return "tcp://127.0.0.1:" + std::to_string(port_); }

 private:
  std::vector<Bytes> streams_;
  int fd_ = -1;
  int port_ = 0;
  std::thread thread_;
};

void expect_same_events(const EventChunk& got, const std::vector<Event>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got.events[i].t, want[i].t) << i;
    EXPECT_EQ(got.events[i].x, want[i].x) << i;
    EXPECT_EQ(got.events[i].y, want[i].y) << i;
    EXPECT_EQ(got.events[i].p, want[i].p) << i;
  }
}

TEST(NetworkStream, ReadsTheBytesOfTheDescribedWireFormat) {
  const std::vector<Event> first = {event(1000, 10, 11, 1), event(1500, 639, 479, 0)};
  const std::vector<Event> second = {event(2000, 0, 0, 1)};
  Bytes stream = io_header(info_xml(640, 480));
  for (const auto& packet : {event_packet(first), event_packet({}), event_packet(second)})
    stream.insert(stream.end(), packet.begin(), packet.end());
  ByteServer server(stream);
  auto reader = open_reader(server.url());
  EXPECT_TRUE(reader->live());
  EXPECT_EQ(reader->format(), Format::aedat4);
  EXPECT_EQ(reader->geometry().width, 640);
  EXPECT_EQ(reader->geometry().height, 480);
  EventChunk all, chunk;
  while (reader->read(chunk)) all.append(chunk);  // ends cleanly when the server closes
  std::vector<Event> want = first;
  want.insert(want.end(), second.begin(), second.end());
  expect_same_events(all, want);
}

TEST(NetworkStream, AStreamBrokenInsideAPacketKeepsWhatCameBeforeAndNamesTheOffset) {
  const std::vector<Event> first = {event(1000, 1, 2, 1), event(1100, 3, 4, 0)};
  Bytes stream = io_header(info_xml(346, 260));
  const std::size_t header_size = stream.size();
  const Bytes good = event_packet(first);
  stream.insert(stream.end(), good.begin(), good.end());
  Bytes broken = event_packet({event(1200, 5, 6, 1)});
  broken.resize(broken.size() - 5);
  stream.insert(stream.end(), broken.begin(), broken.end());
  ByteServer server(stream);
  auto reader = open_reader(server.url());
  EventChunk all, chunk;
  try {
    while (reader->read(chunk)) all.append(chunk);
    FAIL() << "a packet cut short must be an error";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.file(), server.url());
    EXPECT_EQ(e.offset(), header_size + good.size() + 8) << e.what();  // where the cut packet's body starts
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  expect_same_events(all, first);
}

// With reconnect, a server that goes away and comes back (here: closes, then answers again, once
// cleanly and once in the middle of a packet) gives one stream; the stop flag ends it.
TEST(NetworkStream, ReconnectJoinsTheConnectionsIntoOneStream) {
  const std::vector<Event> first = {event(1000, 1, 2, 1)}, second = {event(2000, 3, 4, 0)}, third = {event(3000, 5, 6, 1)};
  const auto stream_of = [](const std::vector<Event>& events, bool cut) {
    Bytes b = io_header(info_xml(346, 260));
    Bytes packet = event_packet(events);
    if (cut) packet.resize(packet.size() - 3);
    b.insert(b.end(), packet.begin(), packet.end());
    return b;
  };
  ByteServer server(std::vector<Bytes>{stream_of(first, false), stream_of(second, true), stream_of(second, false), stream_of(third, false)});
  std::atomic<bool> stop{false};
  ReaderOptions options;
  options.reconnect = true;
  options.stop = &stop;
  auto reader = open_reader(server.url(), options);
  EventChunk all, chunk;
  while (all.size() < 3 && reader->read(chunk)) all.append(chunk);
  stop = true;
  while (reader->read(chunk)) all.append(chunk);
  expect_same_events(all, {first[0], second[0], third[0]});
}

TEST(NetworkStream, AGarbledIOHeaderIsAnErrorAtItsOffset) {
  Bytes stream = io_header(info_xml(346, 260));
  stream[8] = 'X';  // the identifier "IOHE"
  ByteServer server(stream);
  try {
    open_reader(server.url());
    FAIL() << "a bad IOHeader must be refused";
  } catch (const FormatError& e) {
    EXPECT_EQ(e.offset(), 0u);
    EXPECT_NE(std::string(e.what()).find("IOHE"), std::string::npos) << e.what();
  }
}

TEST(NetworkStream, NoServerIsAnErrorNamingTheAddress) {
  const std::string url = "tcp://127.0.0.1:" + std::to_string(free_port());
  try {
    open_reader(url);
    FAIL();
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(url), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("connect"), std::string::npos) << e.what();
  }
}

// A server that never answers the handshake: a listener that does not accept, whose queue is full,
// drops the next connection's SYN, and the kernel would retry it for minutes. The connect gives up
// at its timeout, or at once when stopped, naming the address.
TEST(NetworkStream, AServerThatDoesNotAnswerTimesOutOrIsStopped) {
  const int listener = detail::listen_tcp("tcp://127.0.0.1:0", 0);
  const std::string url = "tcp://127.0.0.1:" + std::to_string(detail::local_port(listener));
  std::vector<int> held;  // connections that filled the queue
  std::string failure;
  for (int k = 0; k < 16 && failure.empty(); ++k) {
    try {
      held.push_back(detail::connect_tcp(url, std::chrono::milliseconds(300)));
    } catch (const FormatError& e) {
      failure = e.what();
    }
  }
  EXPECT_NE(failure.find(url), std::string::npos) << failure;
  EXPECT_NE(failure.find(std::strerror(ETIMEDOUT)), std::string::npos) << failure;
  const std::atomic<bool> stop{true};
  try {
    detail::connect_tcp(url, std::chrono::hours(1), &stop);
    FAIL() << "connected to a full queue";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(std::strerror(EINTR)), std::string::npos) << e.what();
  }
  for (const int fd : held) ::close(fd);
  ::close(listener);
}

// What the server sends two clients is what was written, for each, whole; and the clients read
// it with the same reader as a hand-built stream.
TEST(NetworkStream, TwoClientsOfOneServerEachReceiveEveryEvent) {
  const Geometry g{346, 260};
  const EventChunk input = random_stream(g, 50'000, 1'000, 7, false);
  const std::string port = std::to_string(free_port());
  std::vector<EventChunk> received(2);
  std::vector<std::thread> clients;
  for (std::size_t i = 0; i < 2; ++i)
    clients.emplace_back([&, i] {
      // The server may not be listening yet: retry the connection for a few seconds.
      for (int attempt = 0; attempt < 100; ++attempt) {
        try {
          received[i] = read_all("tcp://127.0.0.1:" + port);
          return;
        } catch (const FormatError& e) {
          if (std::string(e.what()).find("cannot connect") == std::string::npos) throw;
          std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
      }
    });
  WriterOptions wo;
  wo.geometry = g;
  wo.wait_clients = 2;
  auto writer = open_writer("tcp-listen://127.0.0.1:" + port, wo);
  for (std::size_t at = 0; at < input.size(); at += 10'000) {
    EventChunk part;
    part.events.assign(input.events.begin() + static_cast<std::ptrdiff_t>(at),
                       input.events.begin() + static_cast<std::ptrdiff_t>(at + 10'000));
    writer->write(part);
    writer->flush();
  }
  writer->close();
  for (auto& c : clients) c.join();
  for (const auto& r : received) expect_same_events(r, input.events);
}

// A client that stops reading is dropped once it falls the bound behind; the writer never waits
// for it and the other client gets everything.
TEST(NetworkStream, AStalledClientIsDroppedAndNeverSlowsTheOthers) {
  const Geometry g{1280, 720};
  const EventChunk input = random_stream(g, 1'000'000, 0, 3, false);  // 16 MB as uncompressed packets
  const int port = free_port();
  const std::string url = "tcp://127.0.0.1:" + std::to_string(port);
  // The stalled client: connects with a small receive buffer and never reads.
  const int stalled = ::socket(AF_INET, SOCK_STREAM, 0);
  const int small = 4096;
  ::setsockopt(stalled, SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  EventChunk received;
  std::thread reader([&] {
    for (int attempt = 0; attempt < 100; ++attempt) {
      try {
        received = read_all(url);
        return;
      } catch (const FormatError& e) {
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
  });
  std::thread connector([&] {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    for (int attempt = 0; attempt < 100; ++attempt) {
      if (::connect(stalled, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  });
  WriterOptions wo;
  wo.geometry = g;
  wo.wait_clients = 2;
  wo.aedat4_compression = Aedat4Compression::none;
  wo.client_buffer_bytes = 1 << 20;
  auto writer = open_writer("tcp-listen://127.0.0.1:" + std::to_string(port), wo);
  connector.join();
  for (std::size_t at = 0; at < input.size(); at += 8192) {
    EventChunk part;
    const std::size_t end = std::min(input.size(), at + 8192);
    part.events.assign(input.events.begin() + static_cast<std::ptrdiff_t>(at), input.events.begin() + static_cast<std::ptrdiff_t>(end));
    writer->write(part);
    writer->flush();
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // the reading client keeps up
  }
  writer->close();
  reader.join();
  expect_same_events(received, input.events);
  // The stalled client's connection was closed: reading it to the end gives less than half (what
  // the kernel's socket buffers and the bound held when it was dropped).
  std::size_t stalled_bytes = 0;
  char buffer[65536];
  for (ssize_t n; (n = ::recv(stalled, buffer, sizeof buffer, 0)) > 0;) stalled_bytes += static_cast<std::size_t>(n);
  ::close(stalled);
  EXPECT_LT(stalled_bytes, input.size() * 16 / 2);
}

TEST(NetworkStream, OnlyAedat4CanBeServedAndTcpIsAnInput) {
  WriterOptions wo;
  wo.geometry = {346, 260};
  wo.format = Format::text;
  EXPECT_THROW(open_writer("tcp-listen://127.0.0.1:1", wo), FormatError);
  wo.format = Format::unknown;
  EXPECT_THROW(open_writer("tcp://127.0.0.1:1", wo), FormatError);
  EXPECT_THROW(open_reader("tcp-listen://127.0.0.1:1"), FormatError);
  ReaderOptions ro;
  ro.format = Format::evt3;
  EXPECT_THROW(open_reader("tcp://127.0.0.1:1", ro), FormatError);
}

TEST(Pipes, StandardStreamsNeedTheFormatNamed) {
  EXPECT_THROW(open_reader("-"), FormatError);
  WriterOptions wo;
  wo.geometry = {346, 260};
  EXPECT_THROW(open_writer("-", wo), FormatError);
  wo.format = Format::hdf5;
  EXPECT_THROW(open_writer("-", wo), FormatError);
}

}  // namespace
}  // namespace evd::test
