// refractory: an event is kept when its own pixel's previous event is at least `period` older
// (a pixel's first event is kept). dv-processing: 250 us; libcaer: 100 us.
#pragma once

#include <vector>

#include <evdenoise/event_filter.hpp>

namespace evd {

class RefractoryFilter : public EventFilter {
 public:
  RefractoryFilter(const Geometry& geometry, std::int64_t period_us);
  void decide(std::span<const Event> events, std::span<Decision> out) override;
  std::string describe() const override;

 private:
  Geometry geometry_;
  std::int64_t period_us_;
  std::vector<std::int64_t> last_t_;
};

}  // namespace evd
