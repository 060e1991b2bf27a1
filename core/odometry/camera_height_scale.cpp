#include "core/odometry/camera_height_scale.h"

#include <algorithm>
#include <cmath>

namespace devo {

namespace {

// FitGroundPlane with the weights made relative to their mean, so that the score does not
// depend on the depth's units.
GroundPlane FitWithRelativeWeights(const std::vector<Eigen::Vector3d>& points,
                                   std::vector<double> weights, const GroundPlaneOptions& o) {
  double mean = 0;
  for (double w : weights) mean += w / static_cast<double>(weights.size());
  if (mean > 0)
    for (double& w : weights) w /= mean;
  return FitGroundPlane(points, weights, o);
}

}  // namespace

GroundPlane FitGroundPlaneToDepth(const cv::Mat& depth_m, const cv::Mat& sigma_m,
                                  const PinholeCamera& camera) {
  CV_Assert(depth_m.type() == CV_32FC1);
  CV_Assert(sigma_m.empty() || (sigma_m.type() == CV_32FC1 && sigma_m.size() == depth_m.size()));
  const PinholeCamera cam = depth_m.cols == camera.width && depth_m.rows == camera.height
                                ? camera
                                : camera.Resized(depth_m.cols, depth_m.rows);
  const RoadRegion region = RoadRegion::Of(cam);
  constexpr int kStep = 4;
  const int row0 = std::clamp(static_cast<int>(region.row0), 0, depth_m.rows);
  const int col0 = static_cast<int>(region.col0);
  const int col1 = static_cast<int>(region.col1);
  std::vector<Eigen::Vector3d> points;
  std::vector<double> weights;
  for (int v = row0; v < depth_m.rows; v += kStep) {
    const float* d = depth_m.ptr<float>(v);
    const float* s = sigma_m.empty() ? nullptr : sigma_m.ptr<float>(v);
    for (int u = col0; u < col1; u += kStep) {
      if (!(d[u] > 0) || !std::isfinite(d[u])) continue;
      double w = 1.0;
      if (s != nullptr) {
        if (!(s[u] > 0) || !std::isfinite(s[u])) continue;
        w = static_cast<double>(d[u]) * d[u] / (static_cast<double>(s[u]) * s[u]);
      }
      points.push_back(cam.Backproject(u, v, d[u]));
      weights.push_back(w);
    }
  }
  // A level camera: one network depth map's road tilt is not to be trusted (its depth range
  // is compressed, near road too far and far road too near, which tilts the fit, and the
  // height, extrapolated to the camera, follows; docs/results.md "Metric scale").
  GroundPlaneOptions o;
  o.level = true;
  return FitWithRelativeWeights(points, std::move(weights), o);
}

GroundPlane FitGroundPlaneToPoints(const KeyframeData& keyframe, const PinholeCamera& camera) {
  const RoadRegion region = RoadRegion::Of(camera);
  std::vector<Eigen::Vector3d> points;
  std::vector<double> weights;
  for (const DirectPoint& p : keyframe.points) {
    if (!region.Contains(p.u, p.v) || !(p.rho > 0) || !std::isfinite(p.rho)) continue;
    points.push_back(camera.Backproject(p.u, p.v, 1.0 / p.rho));
    const double rel = p.sigma_rho > 0 ? p.sigma_rho / p.rho : 1.0;
    weights.push_back(1.0 / (rel * rel));
  }
  GroundPlaneOptions o;
  o.min_inliers = 10;
  o.min_inlier_share = 0.3;
  return FitWithRelativeWeights(points, std::move(weights), o);
}

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

double CameraHeightScale::Add(size_t frame, const GroundPlane& plane, const std::string& source) {
  HeightEstimate e;
  e.frame = frame;
  e.source = source;
  e.found = plane.found;
  e.fitted_height_m = plane.height;
  e.tilt_deg = plane.tilt_deg;
  e.inliers = plane.inliers;
  e.points = plane.points;
  e.reason = plane.reason;
  if (plane.found && plane.height > 0) e.ratio = options_.height_m / plane.height;
  std::vector<double> found;
  if (e.found) found.push_back(e.ratio);
  for (const auto& h : estimates_)
    if (h.found) found.push_back(h.ratio);
  if (!found.empty()) current_ = Median(found);
  e.applied = current_;
  estimates_.push_back(e);
  return current_;
}

std::vector<double> CameraHeightScale::Smoothed() const {
  std::vector<size_t> with;  // indices of the estimates with a plane
  for (size_t i = 0; i < estimates_.size(); ++i)
    if (estimates_[i].found) with.push_back(i);
  std::vector<double> out(estimates_.size(), 1.0);
  if (with.empty()) return out;
  std::vector<double> all;
  all.reserve(with.size());
  for (size_t i : with) all.push_back(estimates_[i].ratio);
  const double global = Median(all);
  if (options_.window <= 0) {
    std::fill(out.begin(), out.end(), global);
    return out;
  }
  // Centred on each keyframe: the window's estimates with a plane nearest to it in order.
  const auto half = static_cast<std::ptrdiff_t>(options_.window / 2);
  for (size_t i = 0; i < estimates_.size(); ++i) {
    const auto pos =
        static_cast<std::ptrdiff_t>(std::lower_bound(with.begin(), with.end(), i) - with.begin());
    const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(with.size());
    std::ptrdiff_t lo = std::max<std::ptrdiff_t>(0, pos - half);
    std::ptrdiff_t hi = std::min<std::ptrdiff_t>(n, lo + options_.window);
    lo = std::max<std::ptrdiff_t>(0, hi - options_.window);
    std::vector<double> w;
    for (std::ptrdiff_t k = lo; k < hi; ++k) w.push_back(estimates_[with[k]].ratio);
    out[i] = Median(w);
  }
  return out;
}

void CameraHeightScale::Restore(std::vector<HeightEstimate> estimates) {
  estimates_ = std::move(estimates);
  current_ = estimates_.empty() ? 1.0 : estimates_.back().applied;
}

}  // namespace devo
