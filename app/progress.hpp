// A one-line progress display on stderr, shown only when stderr is a terminal.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace evd::app {

class Progress {
 public:
  // `total` is in bytes read, or in items where nothing is read; `unit` names the items counted.
  Progress(std::string label, std::uint64_t total, std::string unit = "events");
  ~Progress();
  // `note` ends the line (e.g. counts of shed events). With no total (a live stream) the line
  // shows the count and the rate without a bar.
  void update(std::uint64_t done, std::uint64_t items, const std::string& note = {});
  void finish();

 private:
  std::string label_, unit_;
  std::uint64_t total_;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace evd::app
