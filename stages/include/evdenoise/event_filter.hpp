// The classical filters (docs/filters.md), behind one interface: events in stream order in, one
// Decision per event out (keep, and a support score in [0, 1]); state carries over between calls.
//
// Time tests are strict, as jAER, dv-processing and libcaer have them: a past event supports
// when t - t_past < dt (so at exactly dt it no longer does). Neighbourhoods are clipped at the
// sensor border: no pixel outside is read and none is missing at the last row or column.
// Events outside the geometry get valid = 0, keep = 0 and change no state.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <evdenoise/event.hpp>

namespace evd {

class EventFilter {
 public:
  virtual ~EventFilter() = default;
  virtual void decide(std::span<const Event> events, std::span<Decision> out) = 0;
  virtual std::string describe() const = 0;  // name and every parameter's value
};

// No time window of a filter (dt, period) may reach this: 2^30 us, about 18 minutes.
constexpr std::int64_t kLongestFilterWindowUs = std::int64_t{1} << 30;

// Parameters of a filter spec: "stcf:k=3,dt=2000". Unknown keys are an error.
using FilterParams = std::map<std::string, double>;

// Builds a filter from a spec: one of baf, nnb, liu, khodamoradi, yang, stcf, refractory,
// hotpixel, with `:key=value,...` parameters; several separated by commas form a chain
// ("hotpixel,stcf:k=3,dt=2000": a token with '=' belongs to the filter before it), where each
// filter sees only what the ones before it kept. Throws std::invalid_argument naming the
// unknown filter, key or bad value.
std::unique_ptr<EventFilter> make_filter(const std::string& spec, const Geometry& geometry);
// The filters of a chain, each as its own spec: "hotpixel,stcf:k=3,dt=2000" gives "hotpixel" and
// "stcf:k=3,dt=2000". Throws std::invalid_argument on an empty part or a parameter before any name.
std::vector<std::string> split_filter_chain(const std::string& spec);

// The settings a parameter-sweep ROC runs for a spec: its last filter's time parameter (dt, or
// refractory's period) at 1/16 .. 16 times its value, each as a whole spec. Empty when the filter
// has no such parameter (hotpixel: a learnt list has no threshold).
struct FilterSweep {
  std::string key;
  std::vector<double> values;
  std::vector<std::string> specs;
};
FilterSweep filter_sweep(const std::string& spec, const Geometry& geometry);

}  // namespace evd
