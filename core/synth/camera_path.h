// The road and the car on it. The road centreline is a planar curve on the ground (straights
// and curves of both signs with smooth transitions); the camera drives in the right lane at
// ~0.5-1.5 m a frame with small pitch/roll and optional stops; frame 0 is at the origin with
// identity orientation (the KITTI convention). World frame = camera frame 0: x right, y down,
// z forward; the ground is the plane y = camera_height_m.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/geometry/se3.h"

namespace devo::synth {

struct PathOptions {
  int frames = 200;
  uint64_t seed = 1;
  bool stops = false;             ///< brake to a halt and restart now and then
  double camera_height_m = 1.65;  ///< above the ground, as KITTI's camera
  double lane_offset_m = 1.8;     ///< right of the centreline
};

/// A point of the centreline: position on the ground (y = 0 here, x-z plane), heading and
/// arc length. Heading 0 looks along +z; positive headings turn toward +x.
struct CentrelinePoint {
  double x = 0.0, z = 0.0;
  double heading_rad = 0.0;
  double s_m = 0.0;
};

class CameraPath {
 public:
  explicit CameraPath(const PathOptions& options);

  const PathOptions& options() const { return options_; }
  size_t frames() const { return poses_.size(); }
  const Pose& WorldFromCam(size_t frame) const { return poses_[frame]; }
  const std::vector<Pose>& poses() const { return poses_; }

  /// Centreline samples every `kStep_m` metres, extending ~200 m beyond the last frame.
  const std::vector<CentrelinePoint>& centreline() const { return centreline_; }
  static constexpr double kStepM = 0.5;
  /// The centreline point at arc length s (clamped to the sampled range, interpolated).
  CentrelinePoint At(double s_m) const;
  double length_m() const { return centreline_.back().s_m; }

 private:
  PathOptions options_;
  std::vector<CentrelinePoint> centreline_;
  std::vector<Pose> poses_;
};

/// Unit vector pointing right of heading `heading_rad` on the ground: (cos, 0, -sin).
Eigen::Vector3d RightOf(double heading_rad);
/// Unit vector along heading: (sin, 0, cos).
Eigen::Vector3d Along(double heading_rad);

}  // namespace devo::synth
