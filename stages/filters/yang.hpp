// Yang / Feng et al. (2020), density filter: each pixel keeps its last K timestamps; an event is
// a candidate when at least `density` of the stored events in the (2r+1)^2 window around it
// (its own pixel included) are within dt, and it is kept unless all that support comes from its
// own pixel (the hot-pixel step). Polarity is ignored. The paper's settings: 5x5, 5 ms, 3.
#pragma once

#include <vector>

#include <evdenoise/event_filter.hpp>

namespace evd {

class YangFilter : public EventFilter {
 public:
  YangFilter(const Geometry& geometry, int radius, std::int64_t dt_us, int density, int history);
  void decide(std::span<const Event> events, std::span<Decision> out) override;
  std::string describe() const override;

 private:
  Geometry geometry_;
  int radius_, density_, history_;
  std::int64_t dt_us_;
  std::vector<std::int64_t> times_;  // [pixel][history], a ring
  std::vector<std::uint8_t> head_;
  // Per pixel, the latest time ever stored: no stored time is later, so a pixel whose latest is
  // dt old has no support to count and its ring is not read (most pixels, most of the time).
  std::vector<std::int64_t> latest_;
};

}  // namespace evd
