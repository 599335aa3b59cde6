#include "stages/kogtl.hpp"

#include <nanoflann.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>

namespace evd {

struct KogtlLabeller::EdgeIndex {
  struct Cloud {
    const std::vector<Eigen::Vector2f>* points;
    std::size_t kdtree_get_point_count() const { return points->size(); }
    float kdtree_get_pt(std::size_t i, std::size_t d) const { return (*points)[i][static_cast<Eigen::Index>(d)]; }
    template <class Box>
    bool kdtree_get_bbox(Box&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Cloud>, Cloud, 2>;

  explicit EdgeIndex(std::vector<Eigen::Vector2f> p) : points(std::move(p)), cloud{&points} {
    if (!points.empty()) tree = std::make_unique<Tree>(2, cloud);
  }
  // Squared distance to the nearest edge pixel, which goes to `at`; infinity without edges.
  float nearest(const Eigen::Vector2f& q, Eigen::Vector2f& at) const {
    if (!tree) return std::numeric_limits<float>::infinity();
    std::uint32_t index = 0;
    float d2 = 0;
    tree->knnSearch(q.data(), 1, &index, &d2);
    at = points[index];
    return d2;
  }

  std::vector<Eigen::Vector2f> points;
  Cloud cloud;
  std::unique_ptr<Tree> tree;
};

KogtlLabeller::KogtlLabeller(const Geometry& geometry, std::vector<ApsFrame> frames, const KogtlConfig& config)
    : geometry_(geometry), frames_(std::move(frames)), config_(config) {
  if (frames_.empty()) throw std::invalid_argument("KoGTL needs APS frames, and there are none");
  for (const ApsFrame& f : frames_)
    if (f.width != geometry.width || f.height != geometry.height)
      throw std::invalid_argument("KoGTL: a frame of " + std::to_string(f.width) + "x" + std::to_string(f.height) + " at t = " + std::to_string(f.t) +
                                  " us for a sensor of " + geometry.to_string());
  if (!(config.band_px >= 0)) throw std::invalid_argument("KoGTL: the band B must be >= 0 pixels");
}

KogtlLabeller::~KogtlLabeller() = default;

std::vector<Eigen::Vector2f> KogtlLabeller::edges(const ApsFrame& frame, const KogtlConfig& config) {
  const cv::Mat gray(frame.height, frame.width, CV_8UC1, const_cast<std::uint8_t*>(frame.pixels.data()));
  cv::Mat edge_map;
  cv::Canny(gray, edge_map, config.canny_low, config.canny_high);
  std::vector<Eigen::Vector2f> points;
  for (int y = 0; y < edge_map.rows; ++y)
    for (int x = 0; x < edge_map.cols; ++x)
      if (edge_map.at<std::uint8_t>(y, x)) points.emplace_back(static_cast<float>(x), static_cast<float>(y));
  return points;
}

std::size_t KogtlLabeller::interval_of(std::int64_t t) const {
  const auto after = std::upper_bound(frames_.begin(), frames_.end(), t, [](std::int64_t v, const ApsFrame& f) { return v < f.t; });
  return after == frames_.begin() ? 0 : static_cast<std::size_t>(after - frames_.begin() - 1);
}

void KogtlLabeller::close_interval(EventChunk& out) {
  if (held_.empty()) return;
  ++stats_.intervals;
  const EdgeIndex edges(KogtlLabeller::edges(frames_[current_], config_));
  const auto n = static_cast<Eigen::Index>(held_.size());
  Eigen::Matrix2Xf source(2, n);
  for (Eigen::Index i = 0; i < n; ++i) source.col(i) << held_.events[static_cast<std::size_t>(i)].x, held_.events[static_cast<std::size_t>(i)].y;
  // ICP: pair each event with its nearest edge pixel under the current fit, keep the close
  // pairs, fit again from scratch on them (the least-squares rigid map), until it settles.
  Eigen::Matrix3f fit = Eigen::Matrix3f::Identity();
  const float pair2 = static_cast<float>(config_.icp_pair_px * config_.icp_pair_px);
  Eigen::Vector2f at;
  for (int iteration = 0; iteration < config_.icp_iterations; ++iteration) {
    std::vector<Eigen::Index> kept;
    Eigen::Matrix2Xf target(2, n);
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector2f q = fit.topLeftCorner<2, 2>() * source.col(i) + fit.topRightCorner<2, 1>();
      if (edges.nearest(q, at) <= pair2) {
        target.col(static_cast<Eigen::Index>(kept.size())) = at;
        kept.push_back(i);
      }
    }
    if (kept.size() < 10) break;
    Eigen::Matrix2Xf from(2, static_cast<Eigen::Index>(kept.size()));
    for (std::size_t k = 0; k < kept.size(); ++k) from.col(static_cast<Eigen::Index>(k)) = source.col(kept[k]);
    const Eigen::Matrix3f next = Eigen::umeyama(from, target.leftCols(static_cast<Eigen::Index>(kept.size())), false);
    const bool settled = (next - fit).cwiseAbs().maxCoeff() < 1e-4f;
    fit = next;
    if (settled) break;
  }
  // A fit should only undo small synchronisation errors; one that moves events far is wrong.
  float shift = 0;
  for (Eigen::Index i = 0; i < n; ++i)
    shift = std::max(shift, (fit.topLeftCorner<2, 2>() * source.col(i) + fit.topRightCorner<2, 1>() - source.col(i)).norm());
  if (shift > config_.max_shift_px) fit.setIdentity();
  else if (!fit.isIdentity(1e-6f)) {
    stats_.mean_shift_px += (shift - stats_.mean_shift_px) / static_cast<double>(++stats_.fitted);
  }
  const float band2 = static_cast<float>(config_.band_px * config_.band_px);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector2f q = fit.topLeftCorner<2, 2>() * source.col(i) + fit.topRightCorner<2, 1>();
    out.events.push_back(held_.events[static_cast<std::size_t>(i)]);
    out.labels.push_back(edges.nearest(q, at) <= band2 ? kReal : kNoise);
  }
  held_.clear();
}

void KogtlLabeller::label(const EventChunk& in, EventChunk& out) {
  for (const Event& e : in.events) {
    const std::size_t k = interval_of(e.t);
    if (k != current_) {
      close_interval(out);
      current_ = k;
    }
    held_.events.push_back(e);
  }
}

void KogtlLabeller::finish(EventChunk& out) { close_interval(out); }

}  // namespace evd
