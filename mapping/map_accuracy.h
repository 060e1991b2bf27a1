// Map accuracy against the synthetic generator's exact surfaces: the occupied voxels of a map
// against a voxelisation of the analytic scene that the same cameras see.
//
// Truth: rays cast through a grid of sub-pixel positions of each listed frame, their exact
// hits between the minimum depth and the maximum range, put into voxels of the map's edge.
// Precision: the fraction of occupied voxels within one voxel (26-neighbourhood) of a true
// one; recall: the fraction of true voxels within one voxel of an occupied one.
#pragma once

#include <cstddef>
#include <set>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/trajectory.h"
#include "mapping/map_builder.h"

namespace devo {

class SyntheticSequence;

struct MapAccuracy {
  size_t occupied = 0, truth = 0;  ///< voxel counts
  double precision = 0, recall = 0;
};

/// The voxel (edge `resolution_m`) that holds `p`.
VoxelKey VoxelOf(const Eigen::Vector3d& p, double resolution_m);

/// Voxels of the surfaces the generator's cameras of `frames` see between `min_depth_m` and
/// `max_range_m` (in the generator's world frame), cast at `rays_per_axis` x `rays_per_axis`
/// rays a pixel.
std::set<VoxelKey> TrueSurfaceVoxels(const SyntheticSequence& sequence,
                                     const std::vector<size_t>& frames, double resolution_m,
                                     double min_depth_m, double max_range_m, int rays_per_axis = 2);

/// Precision and recall of `occupied_centres` against `truth` (one-voxel tolerance).
MapAccuracy CompareVoxels(const std::vector<Eigen::Vector3d>& occupied_centres,
                          const std::set<VoxelKey>& truth, double resolution_m);

}  // namespace devo
