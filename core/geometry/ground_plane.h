// The road plane under a camera, fitted robustly to 3-D points in the camera frame (x right,
// y down, z forward): RANSAC over 3-point planes whose normal is near the camera's down axis,
// scored by the points' weights, then a weighted least-squares refit on the inliers. Its
// distance to the camera centre, against the camera's known height above the road, gives a
// monocular reconstruction its metric scale.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/pinhole_camera.h"

namespace devo {

/// Where the road is looked for in an image: rows from `row0` to the bottom, columns
/// [col0, col1).
struct RoadRegion {
  double row0 = 0, col0 = 0, col1 = 0;
  /// Rows from the principal point plus 30 % of the rest to the bottom, the central 60 % of
  /// the columns: below the horizon of a level camera, clear of most kerbs and parked cars.
  static RoadRegion Of(const PinholeCamera& camera);
  bool Contains(double u, double v) const { return v >= row0 && u >= col0 && u < col1; }
};

struct GroundPlaneOptions {
  double max_tilt_deg = 5.0;  ///< the normal within this of the camera's down axis (0, 1, 0)
  /// The normal held at the camera's down axis (a level camera): only the height is fitted,
  /// RANSAC over single points and a weighted mean of the inliers' heights. For depth whose
  /// shape cannot be trusted to give the road's tilt (a network's, on one image).
  bool level = false;
  /// A point is an inlier within this share of the plane's height (scale-free: 0.08 is 13 cm
  /// at KITTI's 1.65 m).
  double inlier_share_of_height = 0.08;
  int iterations = 200;           ///< RANSAC hypotheses
  int min_inliers = 30;           ///< fewer: no plane
  double min_inlier_share = 0.2;  ///< of the points given; fewer: no plane
  uint32_t seed = 1;              ///< the hypotheses are drawn deterministically from it
};

struct GroundPlane {
  bool found = false;
  Eigen::Vector3d normal{0, 1, 0};  ///< unit, from the camera towards the road (y > 0)
  double height = 0;                ///< distance of the camera centre to the plane (> 0)
  double tilt_deg = 0;              ///< angle of the normal to the camera's down axis
  int inliers = 0;
  int points = 0;      ///< points given
  std::string reason;  ///< why no plane was found
};

/// Fits n . X = height to `points` (camera frame); `weights` (one per point, > 0; empty: all
/// 1) weigh the score and the refit, e.g. 1 / sigma^2 of each point's depth.
GroundPlane FitGroundPlane(const std::vector<Eigen::Vector3d>& points,
                           const std::vector<double>& weights, const GroundPlaneOptions& options);

}  // namespace devo
