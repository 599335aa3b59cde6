// Private: the server side of the DV network stream (docs/network-protocol.md §4). Clients join
// at any time; each is sent the greeting (the IOHeader), then every message broadcast after it
// joined, whole, by a thread of the server's own, so that the writer never waits for a client.
// A client whose unsent bytes would pass the bound, that sends anything (the stream is one way),
// or whose connection fails is dropped with a message; the others go on.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace evd::detail {

struct ServerCounts {
  std::uint64_t joined = 0;
  std::uint64_t dropped = 0;  // for falling behind, sending, or a failed connection
  std::uint64_t refused = 0;  // over the client limit
};

class PacketServer {
 public:
  using Message = std::shared_ptr<const std::vector<std::uint8_t>>;

  PacketServer(const std::string& url, std::vector<std::uint8_t> greeting, std::size_t client_buffer_bytes,
               int max_clients);
  ~PacketServer();
  PacketServer(const PacketServer&) = delete;
  PacketServer& operator=(const PacketServer&) = delete;

  int port() const { return port_; }
  // Returns once `n` clients have joined, or when `stop` is set.
  void wait_for_clients(int n, const std::atomic<bool>* stop);
  void broadcast(Message message);
  // Sends every client what it still has queued (for at most `drain_seconds`), then closes.
  void close(double drain_seconds = 10.0);
  ServerCounts counts() const;

 private:
  struct Client {
    int fd = -1;
    std::string name;
    std::deque<Message> queue;
    std::size_t sent_of_front = 0;
    std::size_t queued_bytes = 0;
    std::string drop_reason;  // set: to be closed
  };

  void run();
  void accept_client();
  void send_some(Client& client);
  void wake();

  std::string url_;
  Message greeting_;
  std::size_t client_buffer_bytes_;
  int max_clients_;
  int listen_fd_ = -1;
  int port_ = -1;
  int wake_pipe_[2] = {-1, -1};
  mutable std::mutex mutex_;
  std::condition_variable joined_;
  std::vector<std::unique_ptr<Client>> clients_;
  ServerCounts counts_;
  bool closing_ = false;
  std::chrono::steady_clock::time_point drain_deadline_;
  std::thread thread_;
};

}  // namespace evd::detail
