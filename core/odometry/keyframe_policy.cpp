#include "core/odometry/keyframe_policy.h"

#include <cmath>

namespace devo {

PointFlow ComputePointFlow(const KeyframeData& keyframe, const PinholeCamera& camera,
                           const Pose& frame_from_keyframe) {
  PointFlow out;
  const Eigen::Matrix3d r = frame_from_keyframe.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = frame_from_keyframe.topRightCorner<3, 1>();
  double sum = 0, sum_t = 0;
  for (const auto& p : keyframe.points) {
    const Eigen::Vector3d x = camera.Backproject(p.u, p.v, 1.0 / p.rho_prior);
    const Eigen::Vector3d full = r * x + t, trans = x + t;
    if (full.z() <= 0.1 || trans.z() <= 0.1) continue;
    const double du = camera.fx * full.x() / full.z() + camera.cx - p.u;
    const double dv = camera.fy * full.y() / full.z() + camera.cy - p.v;
    const double tu = camera.fx * trans.x() / trans.z() + camera.cx - p.u;
    const double tv = camera.fy * trans.y() / trans.z() + camera.cy - p.v;
    sum += du * du + dv * dv;
    sum_t += tu * tu + tv * tv;
    ++out.points;
  }
  if (out.points > 0) {
    out.flow_px = std::sqrt(sum / out.points);
    out.flow_t_px = std::sqrt(sum_t / out.points);
  }
  return out;
}

double KeyframeScore(const PointFlow& flow, double log_exposure_ratio, const PinholeCamera& camera,
                     const KeyframeOptions& o) {
  const double size = camera.width + camera.height;
  return flow.flow_t_px / (o.flow_t * size) + flow.flow_px / (o.flow * size) +
         std::abs(log_exposure_ratio) / o.exposure_log;
}

}  // namespace devo
