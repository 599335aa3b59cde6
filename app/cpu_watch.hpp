// Watches every CPU the program may run on for the times it did not get to run there: one thread
// pinned to each CPU sleeps 5 ms at a time and notes each wake-up that came more than a set gap
// late. The scheduler wakes a thread that mostly sleeps within a millisecond or two even beside
// busy ones, so a long gap is time the CPU was taken away from the whole program (a
// hypervisor running another guest, a higher-priority task, the process stopped): a stall of the
// machine, not of the pipeline. A paced run reads its latency tail and its shedding against it.
//
// Promises: the watch costs 200 wake-ups per CPU per second and nothing else; gaps come sorted
// by the time they ended.
#pragma once

#include <chrono>
#include <mutex>
#include <thread>
#include <vector>

namespace evd::app {

class CpuWatch {
 public:
  struct Gap {
    int cpu;       // the CPU (its number in the system) on which the watcher slept too long
    double end_s;  // when it woke, in seconds since the watch began
    double ms;     // how long it was not run beyond its sleep
  };

  // Starts the watchers. A CPU that cannot be pinned to (a restricted affinity) is not watched.
  explicit CpuWatch(double gap_ms = 20);
  ~CpuWatch();
  CpuWatch(const CpuWatch&) = delete;
  CpuWatch& operator=(const CpuWatch&) = delete;

  // Stops the watchers (once) and returns every gap seen.
  std::vector<Gap> stop();
  const std::vector<int>& cpus() const { return cpus_; }

 private:
  void watch(std::stop_token stop, int cpu);

  double gap_ms_;
  std::chrono::steady_clock::time_point start_;
  std::vector<int> cpus_;
  std::mutex mutex_;
  std::vector<Gap> gaps_;
  std::vector<std::jthread> watchers_;
};

}  // namespace evd::app
