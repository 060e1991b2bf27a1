#include "core/refine/tracking_reference.h"

#include <cmath>

#include "core/common/error.h"

namespace devo {

std::shared_ptr<KeyframeData> BuildTrackingReference(const std::vector<ReferenceKeyframe>& window,
                                                     const PinholeCamera& camera, int cell_px,
                                                     double occlusion_threshold) {
  DEVO_CHECK(!window.empty() && window.back().data != nullptr, "the window has no keyframe");
  const KeyframeData& newest = *window.back().data;
  auto out = std::make_shared<KeyframeData>();
  out->pyramid = newest.pyramid;  // shallow: the images are shared
  out->depth_m = newest.depth_m;
  const cv::Mat& igg = newest.pyramid.at(0).igg;
  const cv::Mat& depth = newest.depth_m;
  const bool occlusion = occlusion_threshold > 0 && !depth.empty();
  DEVO_CHECK(!occlusion || (depth.cols == camera.width && depth.rows == camera.height),
             "the newest keyframe's depth must have the camera's size");
  const int cell = std::max(cell_px, 1);
  const int cols = (camera.width + cell - 1) / cell, rows = (camera.height + cell - 1) / cell;
  // Per cell the index of the point kept (-1: none).
  std::vector<int> kept(static_cast<size_t>(cols * rows), -1);
  const Pose newest_from_world = InverseRigid(window.back().world_from_cam);
  constexpr double kMargin = 3;  // the pattern reaches 2 px, bilinear one more
  for (size_t w = window.size(); w-- > 0;) {
    const Pose newest_from_host = newest_from_world * window[w].world_from_cam;
    const Eigen::Matrix3d r = newest_from_host.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = newest_from_host.topRightCorner<3, 1>();
    for (const auto& p : window[w].data->points) {
      if (!(p.rho > 0)) continue;
      const Eigen::Vector3d x = r * camera.Backproject(p.u, p.v, 1.0 / p.rho) + t;
      if (x.z() <= 0.1) continue;
      const double u = camera.fx * x.x() / x.z() + camera.cx;
      const double v = camera.fy * x.y() / x.z() + camera.cy;
      if (!(u >= kMargin && v >= kMargin && u <= camera.width - 1 - kMargin &&
            v <= camera.height - 1 - kMargin)) {
        continue;
      }
      if (occlusion && w + 1 < window.size() && HiddenIn(depth, u, v, x.z(), occlusion_threshold)) {
        continue;
      }
      const int cell_index = static_cast<int>(v) / cell * cols + static_cast<int>(u) / cell;
      const auto c = static_cast<size_t>(cell_index);
      const double rho = 1.0 / x.z();
      if (kept[c] >= 0 && out->points[static_cast<size_t>(kept[c])].rho >= rho) continue;
      DirectPoint q;
      q.u = u;
      q.v = v;
      q.rho = rho;
      // The prior moves with the point (a depth sigma, carried to the new depth).
      q.rho_prior = p.rho_prior > 0 ? rho * p.rho_prior / p.rho : rho;
      q.sigma_rho = p.sigma_rho * (rho * rho) / (p.rho * p.rho);
      for (size_t i = 0; i < kPattern.size(); ++i) {
        float s[3] = {0, 0, 0};
        SampleBilinear3(igg, u + kPattern[i][0], v + kPattern[i][1], s);
        q.values[i] = s[0];
      }
      if (kept[c] >= 0) {
        out->points[static_cast<size_t>(kept[c])] = q;
      } else {
        kept[c] = static_cast<int>(out->points.size());
        out->points.push_back(q);
      }
    }
  }
  return out;
}

}  // namespace devo
