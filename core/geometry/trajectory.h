// A camera trajectory: one world_from_cam pose per frame, with optional timestamps (TUM files,
// times.txt) and optional frame indices (the indexed 13-number KITTI variant).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/geometry/se3.h"

namespace devo {

struct Trajectory {
  std::vector<Pose> world_from_cam;    ///< pose of each frame, p_world = T * p_cam
  std::vector<double> timestamps_s;    ///< empty, or one per pose
  std::vector<int64_t> frame_indices;  ///< empty, or one per pose (strictly increasing)
  std::filesystem::path source;        ///< the file it was read from, for messages (may be empty)

  size_t size() const { return world_from_cam.size(); }
  bool empty() const { return world_from_cam.empty(); }
  bool has_timestamps() const { return !timestamps_s.empty(); }
  bool has_frame_indices() const { return !frame_indices.empty(); }

  /// Camera centres in the world frame, one column per pose.
  Eigen::Matrix3Xd Positions() const;

  /// Sum of the distances between consecutive positions (metres, double precision).
  double PathLength() const;
};

}  // namespace devo
