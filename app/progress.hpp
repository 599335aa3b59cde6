// A one-line progress display on stderr, shown only when stderr is a terminal.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace evd::app {

class Progress {
 public:
  Progress(std::string label, std::uint64_t total_bytes);
  ~Progress();
  void update(std::uint64_t done_bytes, std::uint64_t events);
  void finish();

 private:
  std::string label_;
  std::uint64_t total_;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace evd::app
