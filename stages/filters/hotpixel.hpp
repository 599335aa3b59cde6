// hotpixel: over the first `learn` microseconds of the stream every event is kept and counted per
// pixel; afterwards the events of pixels that fired at least `min_events` times while learning
// are removed (libcaer: 1 s, 10 000 events).
#pragma once

#include <cstdint>
#include <vector>

#include <evdenoise/event_filter.hpp>

namespace evd {

class HotPixelFilter : public EventFilter {
 public:
  HotPixelFilter(const Geometry& geometry, std::int64_t learn_us, std::uint32_t min_events);
  void decide(std::span<const Event> events, std::span<Decision> out) override;
  std::string describe() const override;
  const std::vector<std::uint32_t>& hot_pixels() const { return hot_; }  // y * width + x, once learnt

 private:
  Geometry geometry_;
  std::int64_t learn_us_;
  std::uint32_t min_events_;
  bool started_ = false, learnt_ = false;
  std::int64_t until_ = 0;
  std::vector<std::uint32_t> count_;
  std::vector<std::uint8_t> is_hot_;
  std::vector<std::uint32_t> hot_;
};

}  // namespace evd
