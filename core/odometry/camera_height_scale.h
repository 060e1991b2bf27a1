// Metric scale from the camera's known height above the road (KITTI: 1.65 m): each keyframe's
// road plane is fitted to its lower-image depth (core/geometry/ground_plane.h), the ratio of the
// known to the fitted height is smoothed along the trajectory (running median of the last
// keyframes with a plane) and multiplies depth and translation from then on.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/config/run_config.h"
#include "core/geometry/ground_plane.h"
#include "core/geometry/pinhole_camera.h"

namespace devo {

/// The road plane of one depth map: points back-projected from the lower image (rows from
/// the principal point plus 30 % of the rest down to the bottom, the central 60 % of the
/// columns, every 4th pixel), weighted by (depth / sigma)^2 where `sigma_m` is given (the
/// inverse relative variance: near points, whose sigma is small in metres, do not dominate).
GroundPlane FitGroundPlaneToDepth(const cv::Mat& depth_m, const cv::Mat& sigma_m,
                                  const PinholeCamera& camera);

struct HeightEstimate {
  size_t frame = 0;
  bool found = false;
  double fitted_height_m = 0;  ///< in the depth's units before this scale
  double tilt_deg = 0;
  int inliers = 0, points = 0;
  double ratio = 0;    ///< known / fitted height (found only)
  double applied = 1;  ///< the smoothed scale applied from this keyframe on
  std::string reason;  ///< why no plane was found
};

class CameraHeightScale {
 public:
  explicit CameraHeightScale(const CameraHeightOptions& options) : options_(options) {}
  bool enabled() const { return options_.height_m > 0; }
  /// Adds the plane of keyframe `frame` (fitted to depth in the model's units) and returns the
  /// scale to apply from now on: the median ratio of the last `window` keyframes with a plane
  /// (1 until the first).
  double Add(size_t frame, const GroundPlane& plane);
  double current() const { return current_; }
  const std::vector<HeightEstimate>& estimates() const { return estimates_; }
  /// Resumes from estimates Add returned before (current() becomes the last one's applied).
  void Restore(std::vector<HeightEstimate> estimates);

 private:
  CameraHeightOptions options_;
  std::vector<HeightEstimate> estimates_;
  double current_ = 1.0;
};

}  // namespace devo
