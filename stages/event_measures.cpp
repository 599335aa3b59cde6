#include "stages/event_measures.hpp"

namespace evd {

void EventMeasures::clear() {
  noise_rate.clear();
  event_rate.clear();
  support_counts.clear();
  activity_own.clear();
  activity_around.clear();
}

}  // namespace evd
