#include "io/detail/packet_server.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <evdenoise/error.hpp>
#include "io/detail/socket.hpp"

namespace evd::detail {

PacketServer::PacketServer(const std::string& url, std::vector<std::uint8_t> greeting, std::size_t client_buffer_bytes,
                           int max_clients)
    : url_(url),
      greeting_(std::make_shared<const std::vector<std::uint8_t>>(std::move(greeting))),
      client_buffer_bytes_(client_buffer_bytes),
      max_clients_(max_clients) {
  listen_fd_ = listen_tcp(url, max_clients > 0 ? max_clients : 1);
  port_ = local_port(listen_fd_);
  if (::pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) {
    ::close(listen_fd_);
    throw FormatError(url, 0, std::string("cannot create the server's wake-up pipe: ") + std::strerror(errno));
  }
  spdlog::info("{}: serving the DV network stream on port {}", url_, port_);
  thread_ = std::thread([this] { run(); });
}

PacketServer::~PacketServer() { close(0.0); }

void PacketServer::wake() {
  const char byte = 1;
  [[maybe_unused]] const ssize_t n = ::write(wake_pipe_[1], &byte, 1);  // a full pipe is awake already
}

void PacketServer::wait_for_clients(int n, const std::atomic<bool>* stop) {
  std::unique_lock lock(mutex_);
  if (n > 0 && counts_.joined < static_cast<std::uint64_t>(n))
    spdlog::info("{}: waiting for {} client{} to connect", url_, n, n == 1 ? "" : "s");
  while (counts_.joined < static_cast<std::uint64_t>(n) && !(stop && stop->load()))
    joined_.wait_for(lock, std::chrono::milliseconds(100));
}

void PacketServer::broadcast(Message message) {
  {
    const std::lock_guard lock(mutex_);
    for (auto& c : clients_) {
      if (!c->drop_reason.empty()) continue;
      if (c->queued_bytes + message->size() > client_buffer_bytes_) {
        c->drop_reason = "it fell " + std::to_string(c->queued_bytes >> 10) + " KiB behind (the bound is " +
                         std::to_string(client_buffer_bytes_ >> 10) + " KiB)";
        continue;
      }
      c->queue.push_back(message);
      c->queued_bytes += message->size();
    }
  }
  wake();
}

ServerCounts PacketServer::counts() const {
  const std::lock_guard lock(mutex_);
  return counts_;
}

void PacketServer::close(double drain_seconds) {
  if (!thread_.joinable()) return;
  {
    const std::lock_guard lock(mutex_);
    closing_ = true;
    drain_deadline_ = std::chrono::steady_clock::now() +
                      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(drain_seconds));
  }
  wake();
  thread_.join();
  for (auto& c : clients_) {
    ::shutdown(c->fd, SHUT_RDWR);
    ::close(c->fd);
  }
  clients_.clear();
  ::close(listen_fd_);
  ::close(wake_pipe_[0]);
  ::close(wake_pipe_[1]);
}

void PacketServer::accept_client() {
  const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
  if (fd < 0) return;
  const std::string name = peer_name(fd);
  const std::lock_guard lock(mutex_);
  if (static_cast<int>(clients_.size()) >= max_clients_) {
    ++counts_.refused;
    spdlog::warn("{}: refused {}: {} clients are connected, the limit", url_, name, clients_.size());
    ::close(fd);
    return;
  }
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  auto client = std::make_unique<Client>();
  client->fd = fd;
  client->name = name;
  client->queue.push_back(greeting_);
  client->queued_bytes = greeting_->size();
  clients_.push_back(std::move(client));
  ++counts_.joined;
  spdlog::info("{}: client {} connected", url_, name);
  joined_.notify_all();
}

// Called with the mutex held; the socket is non-blocking.
void PacketServer::send_some(Client& c) {
  while (!c.queue.empty()) {
    const auto& front = *c.queue.front();
    const ssize_t n = ::send(c.fd, front.data() + c.sent_of_front, front.size() - c.sent_of_front, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return;
      c.drop_reason = std::string("sending failed: ") + std::strerror(errno);
      return;
    }
    c.sent_of_front += static_cast<std::size_t>(n);
    if (c.sent_of_front == front.size()) {
      c.queued_bytes -= front.size();
      c.queue.pop_front();
      c.sent_of_front = 0;
    }
  }
}

void PacketServer::run() {
  std::vector<pollfd> fds;
  for (;;) {
    bool finished = false;
    bool closing = false;
    {
      const std::lock_guard lock(mutex_);
      // Drop the clients marked in broadcast() or below.
      for (auto it = clients_.begin(); it != clients_.end();) {
        Client& c = **it;
        if (c.drop_reason.empty()) {
          ++it;
          continue;
        }
        if (c.drop_reason != "closed") {
          ++counts_.dropped;
          spdlog::warn("{}: dropped client {}: {}", url_, c.name, c.drop_reason);
        } else {
          spdlog::info("{}: client {} disconnected", url_, c.name);
        }
        ::shutdown(c.fd, SHUT_RDWR);
        ::close(c.fd);
        it = clients_.erase(it);
      }
      closing = closing_;
      if (closing) {
        bool drained = true;
        for (const auto& c : clients_) drained = drained && c->queue.empty();
        finished = drained || std::chrono::steady_clock::now() >= drain_deadline_;
      }
      fds.clear();
      fds.push_back({wake_pipe_[0], POLLIN, 0});
      fds.push_back({listen_fd_, static_cast<short>(closing ? 0 : POLLIN), 0});
      for (const auto& c : clients_)
        fds.push_back({c->fd, static_cast<short>(POLLIN | (c->queue.empty() ? 0 : POLLOUT)), 0});
    }
    if (finished) return;
    if (::poll(fds.data(), fds.size(), closing ? 50 : 500) < 0 && errno != EINTR) return;
    if (fds[0].revents & POLLIN) {
      char sink[256];
      while (::read(wake_pipe_[0], sink, sizeof sink) > 0) {
      }
    }
    if (fds[1].revents & POLLIN) accept_client();
    const std::lock_guard lock(mutex_);
    // Clients joined since the poll list was built are at the end, not in `fds`.
    for (std::size_t i = 2; i < fds.size() && i - 2 < clients_.size(); ++i) {
      Client& c = *clients_[i - 2];
      if (c.fd != fds[i].fd || !c.drop_reason.empty()) continue;
      if (fds[i].revents & POLLIN) {
        char byte;
        const ssize_t n = ::recv(c.fd, &byte, 1, MSG_DONTWAIT);
        if (n == 0) c.drop_reason = "closed";
        else if (n > 0) c.drop_reason = "it sent data; the stream is one-way";
        else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) c.drop_reason = std::string("connection failed: ") + std::strerror(errno);
        if (!c.drop_reason.empty()) continue;
      }
      if (fds[i].revents & (POLLERR | POLLHUP)) {
        c.drop_reason = "closed";
        continue;
      }
      if (fds[i].revents & POLLOUT) send_some(c);
    }
  }
}

}  // namespace evd::detail
