#include "core/odometry/camera_height_scale.h"

#include <algorithm>
#include <cmath>

namespace devo {

GroundPlane FitGroundPlaneToDepth(const cv::Mat& depth_m, const cv::Mat& sigma_m,
                                  const PinholeCamera& camera) {
  CV_Assert(depth_m.type() == CV_32FC1);
  CV_Assert(sigma_m.empty() || (sigma_m.type() == CV_32FC1 && sigma_m.size() == depth_m.size()));
  const double sx = depth_m.cols / static_cast<double>(camera.width);
  const double sy = depth_m.rows / static_cast<double>(camera.height);
  const PinholeCamera cam =
      sx == 1.0 && sy == 1.0 ? camera : camera.Resized(depth_m.cols, depth_m.rows);
  constexpr int kStep = 4;
  const int row0 = std::clamp(static_cast<int>(std::ceil(cam.cy + 0.3 * (depth_m.rows - cam.cy))),
                              0, depth_m.rows);
  const int col0 = static_cast<int>(0.2 * depth_m.cols);
  const int col1 = static_cast<int>(0.8 * depth_m.cols);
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
  // Weights relative to their mean, so the score does not depend on the depth's units.
  double mean = 0;
  for (double w : weights) mean += w / static_cast<double>(weights.size());
  if (mean > 0)
    for (double& w : weights) w /= mean;
  return FitGroundPlane(points, weights, GroundPlaneOptions{});
}

double CameraHeightScale::Add(size_t frame, const GroundPlane& plane) {
  HeightEstimate e;
  e.frame = frame;
  e.found = plane.found;
  e.fitted_height_m = plane.height;
  e.tilt_deg = plane.tilt_deg;
  e.inliers = plane.inliers;
  e.points = plane.points;
  e.reason = plane.reason;
  if (plane.found && plane.height > 0) e.ratio = options_.height_m / plane.height;
  std::vector<double> recent;
  if (e.found) recent.push_back(e.ratio);
  for (auto it = estimates_.rbegin();
       it != estimates_.rend() && static_cast<int>(recent.size()) < options_.window; ++it) {
    if (it->found) recent.push_back(it->ratio);
  }
  if (!recent.empty()) {
    std::sort(recent.begin(), recent.end());
    const size_t n = recent.size();
    current_ = n % 2 == 1 ? recent[n / 2] : 0.5 * (recent[n / 2 - 1] + recent[n / 2]);
  }
  e.applied = current_;
  estimates_.push_back(e);
  return current_;
}

void CameraHeightScale::Restore(std::vector<HeightEstimate> estimates) {
  estimates_ = std::move(estimates);
  current_ = estimates_.empty() ? 1.0 : estimates_.back().applied;
}

}  // namespace devo
