#include <evdenoise/event_filter.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "stages/filters/yang.hpp"
#include "stages/filters/khodamoradi.hpp"
#include "stages/filters/neighbour_support.hpp"
#include "stages/filters/refractory.hpp"
#include "stages/filters/hotpixel.hpp"
#include "stages/filters/liu.hpp"

namespace evd {

// The one place that splits a spec's text: commas separate filters, except that a token with '='
// and no ':' is one more parameter of the filter before it ("nnb,dt=5" is "nnb:dt=5").
std::vector<std::string> split_filter_chain(const std::string& text) {
  std::vector<std::string> parts;
  for (std::size_t start = 0; start <= text.size();) {
    const std::size_t comma = text.find(',', start);
    const std::string token = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    start = comma == std::string::npos ? text.size() + 1 : comma + 1;
    if (token.empty()) throw std::invalid_argument("filter spec '" + text + "': an empty part");
    if (token.find('=') != std::string::npos && token.find(':') == std::string::npos) {
      if (parts.empty()) throw std::invalid_argument("filter spec '" + text + "': a parameter before any filter name");
      parts.back() += (parts.back().find(':') == std::string::npos ? ":" : ",") + token;
    } else {
      parts.push_back(token);
    }
  }
  return parts;
}

namespace {

// Filters in a row: each sees only the events the ones before it kept; an event is kept when
// all keep it, with the last filter's score (0 once removed).
class FilterChain : public EventFilter {
 public:
  explicit FilterChain(std::vector<std::unique_ptr<EventFilter>> filters) : filters_(std::move(filters)) {}
  void decide(std::span<const Event> events, std::span<Decision> out) override {
    filters_.front()->decide(events, out);
    std::vector<std::size_t> alive;
    for (std::size_t f = 1; f < filters_.size(); ++f) {
      alive.clear();
      kept_.clear();
      for (std::size_t i = 0; i < events.size(); ++i)
        if (out[i].keep) {
          alive.push_back(i);
          kept_.push_back(events[i]);
        }
      scratch_.resize(kept_.size());
      filters_[f]->decide(kept_, scratch_);
      for (std::size_t i = 0; i < events.size(); ++i)
        if (out[i].valid && !out[i].keep) out[i].score = 0.f;
      for (std::size_t k = 0; k < alive.size(); ++k) out[alive[k]] = scratch_[k];
    }
  }
  std::string describe() const override {
    std::string s;
    for (const auto& f : filters_) s += (s.empty() ? "" : ",") + f->describe();
    return s;
  }

 private:
  std::vector<std::unique_ptr<EventFilter>> filters_;
  std::vector<Event> kept_;
  std::vector<Decision> scratch_;
};

struct Spec {
  std::string name;
  FilterParams params;
};

std::vector<Spec> parse(const std::string& text) {
  std::vector<Spec> specs;
  for (const std::string& part : split_filter_chain(text)) {
    const auto colon = part.find(':');
    specs.push_back({part.substr(0, colon), {}});
    if (colon == std::string::npos) continue;
    const std::string list = part.substr(colon + 1);
    for (std::size_t start = 0; start <= list.size();) {
      const std::size_t comma = list.find(',', start);
      const std::string kv = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      start = comma == std::string::npos ? list.size() + 1 : comma + 1;
      const auto eq = kv.find('=');
      if (eq == std::string::npos) throw std::invalid_argument("filter spec '" + text + "': '" + kv + "' is not key=value");
      const std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
      try {
        std::size_t used = 0;
        const double v = std::stod(value, &used);
        if (used != value.size() || !std::isfinite(v)) throw std::invalid_argument("");
        specs.back().params[key] = v;
      } catch (const std::exception&) {
        throw std::invalid_argument("filter " + specs.back().name + ": " + key + " = '" + value + "' is not a number");
      }
    }
  }
  return specs;
}

// Reads a parameter with its default and marks it used; unknown keys are refused afterwards.
class Params {
 public:
  Params(std::string name, FilterParams p) : name_(std::move(name)), p_(std::move(p)) {}
  double get(const std::string& key, double fallback) {
    const auto it = p_.find(key);
    if (it == p_.end()) return fallback;
    const double v = it->second;
    p_.erase(it);
    return v;
  }
  void done() const {
    if (!p_.empty()) throw std::invalid_argument("filter " + name_ + " has no parameter '" + p_.begin()->first + "'");
  }

 private:
  std::string name_;
  FilterParams p_;
};

std::unique_ptr<EventFilter> make_one(const Spec& spec, const Geometry& g) {
  Params p(spec.name, spec.params);
  std::unique_ptr<EventFilter> f;
  const auto i64 = [](double v) { return static_cast<std::int64_t>(std::llround(v)); };
  if (spec.name == "baf" || spec.name == "nnb" || spec.name == "stcf") {
    NeighbourSupportParams n;
    n.name = spec.name;
    // Defaults: BAF as dv-processing (2 ms); NNb as the paper (3x3, 1 ms); STCF as Guo & Delbruck (k 2, 3x3, same polarity; jAER's 25 ms).
    const double dt = spec.name == "baf" ? 2000 : spec.name == "nnb" ? 1000 : 25000;
    n.dt_us = i64(p.get("dt", dt));
    n.radius = static_cast<int>(p.get("radius", 1));
    n.min_support = static_cast<int>(p.get("k", spec.name == "stcf" ? 2 : 1));
    n.same_polarity = p.get("polarity", spec.name == "stcf" ? 1 : 0) != 0;
    f = std::make_unique<NeighbourSupportFilter>(g, n);
  } else if (spec.name == "liu") {
    f = std::make_unique<LiuFilter>(g, static_cast<int>(p.get("s", 1)), i64(p.get("dt", 1000)));
  } else if (spec.name == "khodamoradi") {
    f = std::make_unique<KhodamoradiFilter>(g, i64(p.get("dt", 1000)));
  } else if (spec.name == "yang") {
    f = std::make_unique<YangFilter>(g, static_cast<int>(p.get("radius", 2)), i64(p.get("dt", 5000)), static_cast<int>(p.get("density", 3)),
                                        static_cast<int>(p.get("history", 8)));
  } else if (spec.name == "refractory") {
    f = std::make_unique<RefractoryFilter>(g, i64(p.get("period", 250)));
  } else if (spec.name == "hotpixel") {
    f = std::make_unique<HotPixelFilter>(g, i64(p.get("learn", 1e6)), static_cast<std::uint32_t>(p.get("min_events", 10000)));
  } else {
    throw std::invalid_argument("unknown filter '" + spec.name + "' (baf, nnb, liu, khodamoradi, yang, stcf, refractory, hotpixel)");
  }
  p.done();
  return f;
}

}  // namespace

std::unique_ptr<EventFilter> make_filter(const std::string& spec, const Geometry& geometry) {
  if (!geometry.known()) throw std::invalid_argument("filters need the sensor geometry");
  std::vector<std::unique_ptr<EventFilter>> filters;
  for (const Spec& s : parse(spec)) filters.push_back(make_one(s, geometry));
  if (filters.size() == 1) return std::move(filters.front());
  return std::make_unique<FilterChain>(std::move(filters));
}

FilterSweep filter_sweep(const std::string& spec, const Geometry& geometry) {
  // The filter's own account of its settings has every default filled in.
  const Spec last = parse(make_filter(spec, geometry)->describe()).back();
  FilterSweep sweep;
  for (const char* key : {"dt", "period"})
    if (last.params.count(key)) {
      sweep.key = key;
      break;
    }
  if (sweep.key.empty()) return sweep;
  const double value = last.params.at(sweep.key);
  for (const double factor : {1.0 / 16, 1.0 / 8, 1.0 / 4, 1.0 / 2, 1.0, 2.0, 4.0, 8.0, 16.0}) {
    const double v = std::max(1.0, std::round(value * factor));
    if (!sweep.values.empty() && v == sweep.values.back()) continue;
    if (v >= static_cast<double>(kLongestFilterWindowUs)) break;
    sweep.values.push_back(v);
    // A later key=value overrides an earlier one in a spec, and belongs to the last filter.
    sweep.specs.push_back(spec + "," + sweep.key + "=" + std::to_string(static_cast<std::int64_t>(v)));
  }
  return sweep;
}

}  // namespace evd
