// What the commands that move a stream (convert, filter) share for live use: pacing a file at its
// recorded rate, the network server's options, stopping cleanly on SIGINT or SIGTERM, and keeping
// the program's memory in RAM.
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <span>
#include <string>
#include <thread>

#include <evdenoise/event.hpp>
#include <evdenoise/writer.hpp>

namespace evd::app {

// Set by the first SIGINT or SIGTERM once install_stop_handlers() ran; a second one ends the
// program at once, as the default would.
const std::atomic<bool>& stop_requested();
void install_stop_handlers();

// Locks every page of the program, now and later, in RAM (mlockall), so that the kernel's reclaim
// (swap, or a DAMON pageout scheme) never makes a live stream wait on a page fault. Returns what
// happened, for the summary: "locked", or why not (the system's refusal, e.g. RLIMIT_MEMLOCK; a
// sanitizer build, whose shadow memory is terabytes of reservations). Never fails the program.
std::string lock_memory_in_ram();

struct LiveFlags {
  double realtime = 0;  // 0: as fast as possible; 1: the recorded rate; 2: twice it
  bool lock_memory = false;
  int wait_clients = -1;  // -1: 1 for a file source, 0 for a live one
  double client_buffer_mb = 64;

  void add_to(CLI::App& command);
  // The writer's network options for a source that is `live` or not.
  void apply(WriterOptions& options, bool live_source) const;
};

// Hands on a stream's events at their recorded rate times `speed`: each slice of at most a
// millisecond of recorded time when its last event is due. Speed 0 hands everything on at once.
class Pacer {
 public:
  explicit Pacer(double speed) : speed_(speed) {}

  template <class Emit>
  void pace(std::span<const Event> events, Emit&& emit) {
    if (speed_ <= 0 || events.empty()) {
      emit(events);
      return;
    }
    if (!started_) {
      started_ = true;
      t0_ = events.front().t;
      wall0_ = std::chrono::steady_clock::now();
    }
    std::size_t begin = 0;
    while (begin < events.size()) {
      std::size_t end = begin + 1;
      const std::int64_t slice_end = events[begin].t + 1000;
      while (end < events.size() && events[end].t < slice_end) ++end;
      const double due_us = static_cast<double>(events[end - 1].t - t0_) / speed_;
      std::this_thread::sleep_until(wall0_ + std::chrono::microseconds(static_cast<std::int64_t>(due_us)));
      emit(events.subspan(begin, end - begin));
      if (stop_requested().load(std::memory_order_relaxed)) return;
      begin = end;
    }
  }

 private:
  double speed_;
  bool started_ = false;
  std::int64_t t0_ = 0;
  std::chrono::steady_clock::time_point wall0_;
};

}  // namespace evd::app
