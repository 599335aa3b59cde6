#include "app/progress.hpp"

#include <cstdio>
#include <unistd.h>

namespace evd::app {

Progress::Progress(std::string label, std::uint64_t total, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total), enabled_(isatty(fileno(stderr)) != 0),
      start_(std::chrono::steady_clock::now()), last_(start_) {}

Progress::~Progress() { finish(); }

void Progress::update(std::uint64_t done, std::uint64_t items, const std::string& note) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::milliseconds(200)) return;
  last_ = now;
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const double fraction = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 0.0;
  const int bar = static_cast<int>(fraction * 30);
  const double rate = seconds > 0 ? static_cast<double>(items) / seconds : 0.0;
  if (total_)
    std::fprintf(stderr, "\r%s [%-30.*s] %5.1f%%", label_.c_str(), bar, "##############################", 100.0 * fraction);
  else
    std::fprintf(stderr, "\r%s", label_.c_str());
  std::fprintf(stderr, "  %llu %s  %.*f %s%s/s %s ", static_cast<unsigned long long>(items), unit_.c_str(), rate >= 1e6 ? 1 : 0,
               rate >= 1e6 ? rate / 1e6 : rate, rate >= 1e6 ? "M " : "", unit_.c_str(), note.c_str());
  std::fflush(stderr);
}

void Progress::finish() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  std::fprintf(stderr, "\r%80s\r", "");
  std::fflush(stderr);
}

}  // namespace evd::app
