// Liu et al. (2015): the background-activity test on a sub-sampled grid. Pixels are grouped in
// 2^S x 2^S blocks with one last timestamp each; an event is kept when its own block or one of
// the 8 neighbouring blocks was written within dt (its own pixel's earlier events count, as the
// block does not tell them apart). The paper's settings: S = 1 and 2, dt = 1 ms.
#pragma once

#include <vector>

#include <evdenoise/event_filter.hpp>

namespace evd {

class LiuFilter : public EventFilter {
 public:
  LiuFilter(const Geometry& geometry, int shift, std::int64_t dt_us);
  void decide(std::span<const Event> events, std::span<Decision> out) override;
  std::string describe() const override;

 private:
  Geometry geometry_;
  int shift_;
  std::int64_t dt_us_;
  int groups_x_, groups_y_;
  std::vector<std::int64_t> last_t_;
};

}  // namespace evd
