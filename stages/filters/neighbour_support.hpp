// The filters that count supporting neighbours in a square around the event, from each pixel's
// last timestamp (and polarity): BAF (Delbruck 2008: any of the 8 neighbours within dt), NNb
// (Padala 2018: no public code, so BAF with 3x3 and one supporter, 1 ms) and STCF (Guo &
// Delbruck 2022: at least k of the (2r+1)^2 - 1 neighbours, same polarity by default). One
// implementation; they differ by parameters. The own pixel never supports itself.
#pragma once

#include <vector>

#include <evdenoise/event_filter.hpp>
#include "stages/time_base.hpp"

namespace evd {

struct NeighbourSupportParams {
  std::string name = "baf";
  int radius = 1;                  // the square is (2 radius + 1)^2
  std::int64_t dt_us = 2000;       // dv-processing's BAF default
  int min_support = 1;             // k
  bool same_polarity = false;
};

class NeighbourSupportFilter : public EventFilter {
 public:
  NeighbourSupportFilter(const Geometry& geometry, const NeighbourSupportParams& params);
  void decide(std::span<const Event> events, std::span<Decision> out) override;
  std::string describe() const override;

 private:
  template <bool kSamePolarity, bool k3x3>
  void run(std::span<const Event> events, std::span<Decision> out);
  std::size_t slot(const Event& e) const;
  std::int32_t offset_of(std::int64_t t);  // time_'s, shifting every grid when the base moves

  Geometry geometry_;
  NeighbourSupportParams params_;
  // Last timestamps on a grid padded by `radius` on every side with "never", so that the test
  // reads a fixed list of offsets with no border branches: one grid for any polarity, or one per
  // polarity when supporters must match; times as stages/time_base.hpp keeps them (the grids of
  // a 346x260 sensor stay in L2).
  std::size_t stride_;
  std::vector<std::ptrdiff_t> offsets_;  // the square around a pixel, the pixel itself left out
  TimeBase time_;
  std::vector<std::int32_t> any_, by_polarity_[2];
};

}  // namespace evd
