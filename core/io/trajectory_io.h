// Reading and writing trajectories in the formats of the field:
//  - KITTI: 12 numbers a line, the row-major 3x4 world_from_cam; frames matched by line;
//  - indexed KITTI: the frame index, then the 12 numbers (frames may be missing);
//  - TUM: `timestamp tx ty tz qx qy qz qw`, '#' comment lines allowed.
// Files are written with 9 significant decimals in exponent form ("%.9e") at least, so evo's
// orthonormality check passes, and through a temporary file and a rename.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "core/geometry/trajectory.h"

namespace devo {

enum class TrajectoryFormat { kAuto, kKitti, kKittiIndexed, kTum };

/// "auto", "kitti", "kitti-indexed", "tum".
std::string_view ToString(TrajectoryFormat format);
/// Inverse of ToString; throws ConfigError on an unknown name.
TrajectoryFormat ParseTrajectoryFormat(std::string_view name);

struct TrajectoryReadOptions {
  /// kAuto decides from the first data line: 12 numbers KITTI, 13 indexed, 8 TUM.
  TrajectoryFormat format = TrajectoryFormat::kAuto;
  /// Rotation blocks whose |R^T R - I| exceeds this are reported with a warning (evo's limit).
  double orthonormal_tolerance = 1e-6;
};

struct TrajectoryFile {
  Trajectory trajectory;
  TrajectoryFormat format = TrajectoryFormat::kKitti;  ///< the format actually read
  int off_orthonormal = 0;  ///< number of rotation blocks beyond the tolerance (warned once)
};

/// Reads a trajectory. Throws IoError(path, line) for a missing or empty file, a line with the
/// wrong count of values, a non-number, NaN or inf, a non-increasing index or a zero quaternion.
TrajectoryFile ReadTrajectoryFile(const std::filesystem::path& path,
                                  const TrajectoryReadOptions& options = {});

/// As ReadTrajectoryFile, from text already in memory; `name` is used in messages.
TrajectoryFile ParseTrajectoryText(std::string_view text, const std::filesystem::path& name,
                                   const TrajectoryReadOptions& options = {});

/// Shorthand for ReadTrajectoryFile(path, {format}).trajectory.
Trajectory ReadTrajectory(const std::filesystem::path& path,
                          TrajectoryFormat format = TrajectoryFormat::kAuto);

/// Formats a trajectory (kKitti, kKittiIndexed or kTum) as file text.
/// kKittiIndexed uses the trajectory's frame indices, or 0..n-1 when it has none; kTum needs
/// timestamps (DataError otherwise).
std::string FormatTrajectory(const Trajectory& trajectory, TrajectoryFormat format);

/// Writes FormatTrajectory(...) to `path` atomically.
void WriteTrajectory(const std::filesystem::path& path, const Trajectory& trajectory,
                     TrajectoryFormat format);

}  // namespace devo
