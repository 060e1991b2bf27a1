// Metric scale from the camera's known height above the road (KITTI: 1.65 m): the road plane
// is fitted to the lower image's 3-D points (core/geometry/ground_plane.h): a depth map's, for
// single images, or a keyframe's refined points, in a run; the ratio of the known to the
// fitted height is smoothed along the trajectory (running median of the last keyframes with a
// plane) and scales depth and translation.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/config/run_config.h"
#include "core/geometry/ground_plane.h"
#include "core/geometry/pinhole_camera.h"
#include "core/refine/keyframe_data.h"

namespace devo {

/// The road plane of one depth map: points back-projected from the lower image (rows from
/// the principal point plus 30 % of the rest down to the bottom, the central 60 % of the
/// columns, every 4th pixel), weighted by (depth / sigma)^2 where `sigma_m` is given (the
/// inverse relative variance: near points, whose sigma is small in metres, do not dominate).
/// The normal is held at the camera's down axis (`GroundPlaneOptions::level`): a single
/// network depth map's road tilt is an artefact of its depth's shape, not the camera's pitch.
GroundPlane FitGroundPlaneToDepth(const cv::Mat& depth_m, const cv::Mat& sigma_m,
                                  const PinholeCamera& camera);

/// The road plane of a keyframe's points at their (refined) inverse depths, from the same
/// region of the image, weighted by (rho / sigma_rho)^2; sparse, so fewer inliers suffice.
GroundPlane FitGroundPlaneToPoints(const KeyframeData& keyframe, const PinholeCamera& camera);

struct HeightEstimate {
  size_t frame = 0;
  bool found = false;
  double fitted_height_m = 0;  ///< in the depth's units before this scale
  double tilt_deg = 0;
  int inliers = 0, points = 0;
  double ratio = 0;    ///< known / fitted height (found only)
  double applied = 1;  ///< the causal scale when it was added (its depth in the map)
  std::string reason;  ///< why no plane was found
  /// What the plane came from: "alignment" (the road's pixels aligned with the next keyframe)
  /// or "points" (the keyframe's refined points).
  std::string source = "points";
};

class CameraHeightScale {
 public:
  explicit CameraHeightScale(const CameraHeightOptions& options) : options_(options) {}
  bool enabled() const { return options_.height_m > 0; }
  /// Adds the plane of keyframe `frame` (fitted in the backend's units) and returns the
  /// causal scale: the median ratio of every keyframe with a plane so far (1 until the first).
  /// The map, which is fused as the run goes, takes it.
  double Add(size_t frame, const GroundPlane& plane, const std::string& source = "points");
  double current() const { return current_; }
  /// The scale of each estimate for the trajectory, written at the end: `window` 0, one scale
  /// for all (the median of every ratio: the backend's shape is kept); N, the median of the N
  /// ratios centred on it (follows a scale that drifts, at the price of wiggles).
  std::vector<double> Smoothed() const;
  const std::vector<HeightEstimate>& estimates() const { return estimates_; }
  /// Resumes from estimates Add returned before (current() becomes the last one's applied).
  void Restore(std::vector<HeightEstimate> estimates);

 private:
  CameraHeightOptions options_;
  std::vector<HeightEstimate> estimates_;
  double current_ = 1.0;
};

}  // namespace devo
