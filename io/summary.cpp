#include <evdenoise/summary.hpp>

#include <algorithm>

namespace evd {

void StreamSummary::add(const EventChunk& chunk) {
  for (std::size_t i = 0; i < chunk.size(); ++i) {
    const Event& e = chunk.events[i];
    if (events == 0) first_t = e.t;
    else if (e.t < last_t) ++non_monotonic;
    last_t = e.t;
    ++events;
    on += e.p != 0;
    min_x = std::min<int>(min_x, e.x);
    max_x = std::max<int>(max_x, e.x);
    min_y = std::min<int>(min_y, e.y);
    max_y = std::max<int>(max_y, e.y);
    // Floor division, so that negative times fall in the right window too.
    const std::int64_t w = e.t >= 0 ? e.t / peak_window_us : -((-e.t + peak_window_us - 1) / peak_window_us);
    if (w != window_) {
      window_ = w;
      window_events_ = 0;
    }
    peak_window_events = std::max(peak_window_events, ++window_events_);
  }
  if (chunk.has_labels()) {
    labelled += chunk.size();
    for (auto l : chunk.labels) label_real += l != 0;
  }
}

double StreamSummary::mean_rate_ev_per_s() const {
  return duration_us() > 0 ? static_cast<double>(events) * 1e6 / static_cast<double>(duration_us()) : 0.0;
}

double StreamSummary::peak_rate_ev_per_s() const {
  return static_cast<double>(peak_window_events) * 1e6 / static_cast<double>(peak_window_us);
}

}  // namespace evd
