#include "mapping/map_accuracy.h"

#include <cmath>

#include "core/synth/synthetic_sequence.h"

namespace devo {
namespace {

bool NearAny(const VoxelKey& k, const std::set<VoxelKey>& set) {
  for (int64_t dx = -1; dx <= 1; ++dx) {
    for (int64_t dy = -1; dy <= 1; ++dy) {
      for (int64_t dz = -1; dz <= 1; ++dz) {
        if (set.count({k.x + dx, k.y + dy, k.z + dz}) != 0) return true;
      }
    }
  }
  return false;
}

}  // namespace

VoxelKey VoxelOf(const Eigen::Vector3d& p, double resolution_m) {
  return {static_cast<int64_t>(std::floor(p.x() / resolution_m)),
          static_cast<int64_t>(std::floor(p.y() / resolution_m)),
          static_cast<int64_t>(std::floor(p.z() / resolution_m))};
}

std::set<VoxelKey> TrueSurfaceVoxels(const SyntheticSequence& sequence,
                                     const std::vector<size_t>& frames, double resolution_m,
                                     double min_depth_m, double max_range_m, int rays_per_axis) {
  std::set<VoxelKey> truth;
  const PinholeCamera& cam = sequence.camera();
  const double step = 1.0 / static_cast<double>(rays_per_axis);
  for (const size_t frame : frames) {
    const Pose& world_from_cam = sequence.WorldFromCam(frame);
    const Eigen::Matrix3d r = world_from_cam.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = world_from_cam.topRightCorner<3, 1>();
    for (double v = 0; v < cam.height; v += step) {
      for (double u = 0; u < cam.width; u += step) {
        const SynthRay ray = sequence.Cast(frame, u, v);
        if (ray.depth_m <= min_depth_m || ray.depth_m > max_range_m) continue;
        const Eigen::Vector3d pc((u - cam.cx) / cam.fx * ray.depth_m,
                                 (v - cam.cy) / cam.fy * ray.depth_m, ray.depth_m);
        truth.insert(VoxelOf(r * pc + t, resolution_m));
      }
    }
  }
  return truth;
}

MapAccuracy CompareVoxels(const std::vector<Eigen::Vector3d>& occupied_centres,
                          const std::set<VoxelKey>& truth, double resolution_m) {
  std::set<VoxelKey> occupied;
  for (const auto& c : occupied_centres) occupied.insert(VoxelOf(c, resolution_m));
  MapAccuracy a;
  a.occupied = occupied.size();
  a.truth = truth.size();
  size_t good = 0, found = 0;
  for (const auto& k : occupied) good += NearAny(k, truth) ? 1 : 0;
  for (const auto& k : truth) found += NearAny(k, occupied) ? 1 : 0;
  a.precision =
      occupied.empty() ? 0.0 : static_cast<double>(good) / static_cast<double>(a.occupied);
  a.recall = truth.empty() ? 0.0 : static_cast<double>(found) / static_cast<double>(a.truth);
  return a;
}

}  // namespace devo
