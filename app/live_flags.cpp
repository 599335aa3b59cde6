#include "app/live_flags.hpp"

#include <sys/mman.h>

#include <cerrno>
#include <csignal>
#include <cstring>

namespace evd::app {
namespace {

std::atomic<bool> g_stop{false};

extern "C" void on_stop_signal(int signal) {
  g_stop.store(true);
  std::signal(signal, SIG_DFL);
}

}  // namespace

const std::atomic<bool>& stop_requested() { return g_stop; }

void install_stop_handlers() {
  // Without SA_RESTART, so that a blocking read or wait returns and sees the flag.
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

std::string lock_memory_in_ram() {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return "not locked (a sanitizer build)";
#else
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) return std::string("not locked: ") + std::strerror(errno);
  return "locked";
#endif
}

void LiveFlags::add_to(CLI::App& c) {
  c.add_option("--realtime", realtime,
               "replay a file at its recorded rate, or SPEED times it (e.g. --realtime 2); without a value: 1")
      ->expected(0, 1)
      ->default_str("1");
  c.add_flag("--lock-memory", lock_memory,
             "keep the program's memory in RAM (mlockall), so that no page fault delays a live stream (needs RLIMIT_MEMLOCK or root)");
  c.add_option("--wait-clients", wait_clients,
               "tcp-listen:// output: wait for N clients before starting (default 1 for a file source, 0 for a live one)")
      ->check(CLI::NonNegativeNumber);
  c.add_option("--client-buffer-mb", client_buffer_mb, "tcp-listen:// output: a client this far behind is dropped")
      ->check(CLI::PositiveNumber);
}

void LiveFlags::apply(WriterOptions& options, bool live_source) const {
  options.wait_clients = wait_clients >= 0 ? wait_clients : live_source ? 0 : 1;
  options.client_buffer_bytes = static_cast<std::size_t>(client_buffer_mb * 1024 * 1024);
  options.stop = &stop_requested();
}

}  // namespace evd::app
