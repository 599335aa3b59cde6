#include "app/cpu_watch.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>

namespace evd::app {

CpuWatch::CpuWatch(double gap_ms) : gap_ms_(gap_ms), start_(std::chrono::steady_clock::now()) {
  cpu_set_t allowed;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) return;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &allowed)) cpus_.push_back(cpu);
  for (int cpu : cpus_) watchers_.emplace_back([this, cpu](std::stop_token stop) { watch(stop, cpu); });
}

CpuWatch::~CpuWatch() { stop(); }

void CpuWatch::watch(std::stop_token stop, int cpu) {
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  if (pthread_setaffinity_np(pthread_self(), sizeof one, &one) != 0) return;
  using clock = std::chrono::steady_clock;
  constexpr auto kSleep = std::chrono::milliseconds(5);
  auto last = clock::now();
  while (!stop.stop_requested()) {
    std::this_thread::sleep_for(kSleep);
    const auto now = clock::now();
    const double late_ms = std::chrono::duration<double, std::milli>(now - last - kSleep).count();
    if (late_ms > gap_ms_) {
      const std::lock_guard lock(mutex_);
      gaps_.push_back({cpu, std::chrono::duration<double>(now - start_).count(), late_ms});
    }
    last = now;
  }
}

std::vector<CpuWatch::Gap> CpuWatch::stop() {
  for (auto& w : watchers_) w.request_stop();
  watchers_.clear();  // joins
  const std::lock_guard lock(mutex_);
  std::sort(gaps_.begin(), gaps_.end(), [](const Gap& a, const Gap& b) { return a.end_s < b.end_s; });
  return gaps_;
}

}  // namespace evd::app
