// KoGTL labelling (Alkendi et al., Section III-A): the events between two consecutive APS frames
// are fitted by ICP (2-D rigid, nearest edge pixel by k-d tree, least squares by Eigen's
// Umeyama) onto the Canny edges of the first of the two frames; an event within B pixels of an
// edge after the fit is real (1), any other noise (0).
//
// Promises: every event gets exactly one label, in input order; events before the first frame
// are fitted to it, after the last frame to the last. Streaming: one frame interval of events is
// held at a time.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "io/aps_frames.hpp"
#include <evdenoise/event.hpp>

namespace evd {

struct KogtlConfig {
  double band_px = 2;          // the paper's B
  double canny_low = 40, canny_high = 120;
  int icp_iterations = 30;
  double icp_pair_px = 4;      // pairs farther apart take no part in the fit (noise, mostly)
  double max_shift_px = 6;     // a fit that moves the events farther is not trusted: no fit
};

struct KogtlStats {
  std::uint64_t intervals = 0, fitted = 0;  // frame intervals with events; those ICP moved
  double mean_shift_px = 0;                 // of the fitted intervals
};

class KogtlLabeller {
 public:
  // `frames` in time order, at least one, each the sensor's size. Throws std::invalid_argument.
  KogtlLabeller(const Geometry& geometry, std::vector<ApsFrame> frames, const KogtlConfig& config);
  ~KogtlLabeller();

  // Takes events in stream order; appends to `out` those whose interval is complete, labelled.
  void label(const EventChunk& in, EventChunk& out);
  // Labels what is left.
  void finish(EventChunk& out);
  const KogtlStats& stats() const { return stats_; }

  // The edge pixels of a frame (Canny), for tests and pictures.
  static std::vector<Eigen::Vector2f> edges(const ApsFrame& frame, const KogtlConfig& config);

 private:
  struct EdgeIndex;
  void close_interval(EventChunk& out);
  std::size_t interval_of(std::int64_t t) const;

  Geometry geometry_;
  std::vector<ApsFrame> frames_;
  KogtlConfig config_;
  std::size_t current_ = 0;  // the interval being gathered
  EventChunk held_;
  KogtlStats stats_;
};

}  // namespace evd
