// Private: the TCP endpoints of the network input and output ("tcp://HOST:PORT" connects,
// "tcp-listen://HOST:PORT" listens), as plain POSIX sockets. Failures are FormatErrors naming
// the endpoint.
#pragma once

#include <atomic>
#include <chrono>
#include <string>

namespace evd::detail {

// A connected stream socket (blocking, TCP_NODELAY) to the server `url` names. A server that does
// not answer (a host that drops the handshake, a listener whose queue is full) is an error after
// `timeout`, or as soon as `*stop` is set: the kernel alone would retry for about two minutes.
int connect_tcp(const std::string& url, std::chrono::milliseconds timeout = std::chrono::seconds(10),
                const std::atomic<bool>* stop = nullptr);
// A listening socket bound to the address `url` names (port 0: any free port).
int listen_tcp(const std::string& url, int backlog);
// The local port a socket is bound to.
int local_port(int fd);
// "HOST:PORT" of a connected socket's peer, for messages.
std::string peer_name(int fd);

}  // namespace evd::detail
