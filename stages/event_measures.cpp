#include "stages/event_measures.hpp"

namespace evd {

void EventMeasures::clear() {
  noise_rate.clear();
  event_rate.clear();
  support_counts.clear();
  activity_own.clear();
  activity_around.clear();
}

void copy_measures(const EventMeasures& m, std::size_t i, GraphBatch& batch, std::size_t slot) {
  if (!m.noise_rate.empty()) batch.noise_rate[slot] = m.noise_rate[i];
  if (!m.event_rate.empty()) batch.event_rate[slot] = m.event_rate[i];
  if (!m.activity_own.empty()) {
    batch.activity_own[slot] = m.activity_own[i];
    batch.activity_around[slot] = m.activity_around[i];
  }
  const std::size_t windows = batch.support_windows;
  for (std::size_t d = 0; d < windows; ++d) batch.support_counts[d * batch.capacity + slot] = m.support_counts[i * windows + d];
}

}  // namespace evd
