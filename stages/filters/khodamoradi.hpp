// Khodamoradi & Kastner (2018), O(N) memory: per column the last event's (t, y), per row the
// last event's (t, x). An event is kept when the memory of its own or an adjacent column holds
// an event within dt at an adjacent row (|dy| <= 1), or that of its own or an adjacent row one
// at an adjacent column (|dx| <= 1). Polarity is ignored, as in jAER (E-MLB's version requires
// it to match). The paper's setting: dt = 1 ms.
#pragma once

#include <vector>

#include <evdenoise/event_filter.hpp>

namespace evd {

class KhodamoradiFilter : public EventFilter {
 public:
  KhodamoradiFilter(const Geometry& geometry, std::int64_t dt_us);
  void decide(std::span<const Event> events, std::span<Decision> out) override;
  std::string describe() const override;

 private:
  struct Memory {
    std::int64_t t;
    int at;  // the row of a column's last event, or the column of a row's
  };
  Geometry geometry_;
  std::int64_t dt_us_;
  std::vector<Memory> columns_, rows_;
};

}  // namespace evd
