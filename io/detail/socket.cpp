#include "io/detail/socket.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>

#include <evdenoise/error.hpp>
#include <evdenoise/format.hpp>

namespace evd::detail {
namespace {

struct HostPort {
  std::string host, port;
};

HostPort split(const std::string& url) {
  const std::size_t scheme = url.find("://");
  const std::string rest = scheme == std::string::npos ? url : url.substr(scheme + 3);
  HostPort hp;
  if (!rest.empty() && rest[0] == '[') {  // [IPv6]:PORT
    const std::size_t close = rest.find(']');
    if (close != std::string::npos && close + 1 < rest.size() && rest[close + 1] == ':') {
      hp.host = rest.substr(1, close - 1);
      hp.port = rest.substr(close + 2);
    }
  } else if (const std::size_t colon = rest.rfind(':'); colon != std::string::npos) {
    hp.host = rest.substr(0, colon);
    hp.port = rest.substr(colon + 1);
  }
  if (hp.port.empty() || hp.port.find_first_not_of("0123456789") != std::string::npos)
    throw FormatError(url, 0, "not an address of the form tcp://HOST:PORT");
  return hp;
}

struct AddressList {
  addrinfo* head = nullptr;
  ~AddressList() {
    if (head) freeaddrinfo(head);
  }
};

AddressList resolve(const std::string& url, const HostPort& hp, bool passive) {
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  if (passive) hints.ai_flags = AI_PASSIVE;
  AddressList list;
  const int rc = getaddrinfo(hp.host.empty() ? nullptr : hp.host.c_str(), hp.port.c_str(), &hints, &list.head);
  if (rc != 0) throw FormatError(url, 0, std::string("cannot resolve the host: ") + gai_strerror(rc));
  return list;
}

// The first of the addresses `url` resolves to on which `use(fd, address)` succeeds: that
// socket; otherwise a FormatError saying `what` failed, with the last error.
template <class Use>
int first_socket(const std::string& url, bool passive, const char* what, Use use) {
  const AddressList list = resolve(url, split(url), passive);
  int error = 0;
  for (const addrinfo* a = list.head; a; a = a->ai_next) {
    const int fd = ::socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC, a->ai_protocol);
    if (fd >= 0 && use(fd, *a)) return fd;
    error = errno;
    if (fd >= 0) ::close(fd);
  }
  throw FormatError(url, 0, std::string(what) + ": " + std::strerror(error));
}

// connect() on a non-blocking socket, then a wait for the handshake in slices that look at `stop`;
// errno says why it failed (ETIMEDOUT when the time ran out, EINTR when stopped).
bool connect_within(int fd, const addrinfo& a, std::chrono::milliseconds timeout, const std::atomic<bool>* stop) {
  const int flags = ::fcntl(fd, F_GETFL);
  if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) != 0) return false;
  if (::connect(fd, a.ai_addr, a.ai_addrlen) != 0) {
    if (errno != EINPROGRESS) return false;
    const auto give_up = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (stop && stop->load()) {
        errno = EINTR;
        return false;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(give_up - std::chrono::steady_clock::now());
      if (left.count() <= 0) {
        errno = ETIMEDOUT;
        return false;
      }
      pollfd p{fd, POLLOUT, 0};
      const int ready = ::poll(&p, 1, static_cast<int>(std::min<std::int64_t>(left.count(), 100)));
      if (ready < 0 && errno != EINTR) return false;
      if (ready > 0) break;
    }
    int error = 0;
    socklen_t length = sizeof error;
    if (::getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &length) != 0) return false;
    if (error != 0) {
      errno = error;
      return false;
    }
  }
  return ::fcntl(fd, F_SETFL, flags) == 0;
}

}  // namespace

int connect_tcp(const std::string& url, std::chrono::milliseconds timeout, const std::atomic<bool>* stop) {
  return first_socket(url, false, "cannot connect", [timeout, stop](int fd, const addrinfo& a) {
    if (!connect_within(fd, a, timeout, stop)) return false;
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    return true;
  });
}

int listen_tcp(const std::string& url, int backlog) {
  return first_socket(url, true, "cannot listen", [backlog](int fd, const addrinfo& a) {
    const int one = 1;
    ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    return ::bind(fd, a.ai_addr, a.ai_addrlen) == 0 && ::listen(fd, backlog) == 0;
  });
}

int local_port(int fd) {
  sockaddr_storage address{};
  socklen_t length = sizeof address;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) return -1;
  if (address.ss_family == AF_INET) return ntohs(reinterpret_cast<const sockaddr_in*>(&address)->sin_port);
  if (address.ss_family == AF_INET6) return ntohs(reinterpret_cast<const sockaddr_in6*>(&address)->sin6_port);
  return -1;
}

std::string peer_name(int fd) {
  sockaddr_storage address{};
  socklen_t length = sizeof address;
  if (::getpeername(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) return "unknown peer";
  char host[NI_MAXHOST], port[NI_MAXSERV];
  if (getnameinfo(reinterpret_cast<const sockaddr*>(&address), length, host, sizeof host, port, sizeof port,
                  NI_NUMERICHOST | NI_NUMERICSERV) != 0)
    return "unknown peer";
  return std::string(host) + ":" + port;
}

}  // namespace evd::detail
