#include "stages/filters/hotpixel.hpp"

#include <stdexcept>

namespace evd {

HotPixelFilter::HotPixelFilter(const Geometry& geometry, std::int64_t learn_us, std::uint32_t min_events)
    : geometry_(geometry), learn_us_(learn_us), min_events_(min_events),
      count_(static_cast<std::size_t>(geometry.width) * static_cast<std::size_t>(geometry.height), 0), is_hot_(count_.size(), 0) {
  if (learn_us < 1) throw std::invalid_argument("hotpixel: the learning time must be at least 1 us");
  if (min_events < 1) throw std::invalid_argument("hotpixel: min_events must be at least 1");
}

void HotPixelFilter::decide(std::span<const Event> events, std::span<Decision> out) {
  for (std::size_t i = 0; i < events.size(); ++i) {
    const Event& e = events[i];
    if (!geometry_.contains(e.x, e.y)) {
      out[i] = Decision{0.f, 0, 0};
      continue;
    }
    if (!started_) {
      started_ = true;
      until_ = e.t + learn_us_;
    }
    const std::size_t p = static_cast<std::size_t>(e.y) * static_cast<std::size_t>(geometry_.width) + static_cast<std::size_t>(e.x);
    if (!learnt_ && e.t >= until_) {
      learnt_ = true;
      for (std::size_t q = 0; q < count_.size(); ++q)
        if (count_[q] >= min_events_) {
          is_hot_[q] = 1;
          hot_.push_back(static_cast<std::uint32_t>(q));
        }
    }
    if (!learnt_) {
      ++count_[p];
      out[i] = Decision{1.f, 1, 1};
      continue;
    }
    out[i] = Decision{is_hot_[p] ? 0.f : 1.f, static_cast<std::uint8_t>(!is_hot_[p]), 1};
  }
}

std::string HotPixelFilter::describe() const { return "hotpixel:learn=" + std::to_string(learn_us_) + ",min_events=" + std::to_string(min_events_); }

}  // namespace evd
