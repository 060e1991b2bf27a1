// Map fusion behind a small interface in devo's own types: each final keyframe's depth is
// fused into an OctoMap (ColorOcTree, ray insertion of sub-sampled pixels with a maximum
// range, a minimum depth, sky/invalid and too-uncertain pixels skipped) and gathered into a
// coloured world-frame point cloud (PCL voxel grid, optional statistical outlier removal).
// OctoMap and PCL types never leave mapping/*.cpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/se3.h"

namespace devo {

struct MapSettings {
  double resolution_m = 0.25;
  double max_range_m = 30.0;
  double min_depth_m = 1.0;
  int pixel_step = 4;
  /// Pixels with uncertainty / depth above this are skipped (<= 0: use every pixel) ...
  double max_relative_uncertainty = 0.3;
  /// ... unless below this many times the keyframe's median uncertainty / depth (a model's
  /// uncertainty has its own scale: the filter follows it; 0: the fixed bound alone).
  double uncertainty_vs_median = 1.25;
  double prob_hit = 0.7, prob_miss = 0.4;
  double clamp_min = 0.12, clamp_max = 0.97;
  double cloud_voxel_m = 0.1;
  bool outlier_removal = true;
  /// A keyframe is fused only when it is at least this far from the last one fused, or turned
  /// min_turn_deg from it (the first always): at ~1 m a frame nearly every frame is a
  /// keyframe, and neighbouring depth maps see the same space. 0: every keyframe.
  double min_spacing_m = 0.0;
  double min_turn_deg = 10.0;
  /// false: plain insertPointCloud of every sub-sampled pixel (no uncertainty test, no
  /// colour), the benchmark's baseline.
  bool weighting = true;
};

struct MapKeyframe {
  Pose world_from_cam = Pose::Identity();
  cv::Mat bgr;            ///< CV_8UC3 (colours), may be empty
  cv::Mat depth_m;        ///< CV_32FC1, 0 = none (sky)
  cv::Mat uncertainty_m;  ///< CV_32FC1 or empty
  PinholeCamera camera;   ///< at the depth map's size
};

/// What each filter did to the sub-sampled pixels of the fused keyframes.
struct MapFilterCounts {
  size_t sampled = 0;           ///< pixels looked at (every pixel_step-th)
  size_t invalid = 0;           ///< no depth (sky) or not finite
  size_t below_min_depth = 0;   ///< map.min_depth_m
  size_t too_uncertain = 0;     ///< map.max_relative_uncertainty / uncertainty_vs_median
  size_t beyond_max_range = 0;  ///< inserted as free space only, out of the cloud (max_range_m)
};

struct MapStats {
  MapFilterCounts filters;
  size_t nodes = 0, occupied_voxels = 0, points_inserted = 0, cloud_points = 0;
  size_t memory_bytes = 0;
  double resolution_m = 0;
};

/// An axis-aligned voxel key at the map resolution (for evaluation).
struct VoxelKey {
  int64_t x = 0, y = 0, z = 0;
  bool operator<(const VoxelKey& o) const {
    return x != o.x ? x < o.x : (y != o.y ? y < o.y : z < o.z);
  }
};

class MapBuilder {
 public:
  explicit MapBuilder(const MapSettings& settings);
  ~MapBuilder();
  MapBuilder(const MapBuilder&) = delete;
  MapBuilder& operator=(const MapBuilder&) = delete;

  /// Fuses the keyframe (false: skipped by the spacing rule).
  bool Insert(const MapKeyframe& keyframe);
  MapStats Stats() const;
  /// The map's memory (octree and gathered cloud) without walking the tree.
  size_t MemoryBytes() const;
  /// Centres of the occupied leaves (world frame).
  std::vector<Eigen::Vector3d> OccupiedCentres() const;

  /// Writes whichever paths are non-empty (each through a temporary file and a rename).
  MapStats Save(const std::filesystem::path& bt, const std::filesystem::path& ot,
                const std::filesystem::path& pcd, const std::filesystem::path& ply);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// What a map file holds, read back with OctoMap's or PCL's own readers.
struct MapFileInfo {
  std::string kind;  ///< "octree" or "cloud"
  size_t nodes = 0, occupied = 0, points = 0;
  double resolution_m = 0;
  Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
};
/// Reads a .bt/.ot/.pcd/.ply file; throws IoError naming the file when it is corrupt.
MapFileInfo ReadMapFile(const std::filesystem::path& path);

/// Converts a map file: an octree (.bt/.ot) to .bt, .ot, or to its occupied voxel centres as
/// a cloud (.pcd/.ply); a cloud (.pcd/.ply) to the other cloud format.
void ConvertMapFile(const std::filesystem::path& in, const std::filesystem::path& out);

}  // namespace devo

namespace devo {

/// Draws a map file (cloud: its colours; octree: occupied voxel centres shaded by height) as
/// seen from above and behind the start, with OpenCV, into a PNG of `width` x `height`.
void RenderMapView(const std::filesystem::path& map_file, const std::filesystem::path& png,
                   int width = 960, int height = 540);

}  // namespace devo
