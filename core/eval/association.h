// Matching estimated poses to ground-truth poses before any metric.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/trajectory.h"

namespace devo {

enum class MatchMethod {
  kLine,       ///< pose i with pose i (KITTI files); lengths must agree
  kIndex,      ///< by the frame index of an indexed estimate (frames may be missing)
  kTimestamp,  ///< by nearest timestamp within a tolerance (TUM files)
};

const char* ToString(MatchMethod method);

struct Association {
  MatchMethod method = MatchMethod::kLine;
  std::vector<size_t> gt;   ///< matched ground-truth pose numbers
  std::vector<size_t> est;  ///< matched estimated pose numbers, same length
  /// Frame number of each pair in the evaluated sequence: the ground-truth frame (line or
  /// index), or the pair's rank for timestamp matching (where the matched ground truth is
  /// itself the sequence).
  std::vector<int64_t> frames;
};

/// Matches `est` to `gt`: by index when `est` is indexed; by timestamp when both carry
/// timestamps and either has no frame meaning (TUM), within `max_time_diff_s`; else by line.
/// Throws IoError naming the estimate when lengths differ for line matching, when an index
/// lies beyond the ground truth, or when nothing matches.
Association Associate(const Trajectory& gt, const Trajectory& est, double max_time_diff_s,
                      bool by_timestamp);

}  // namespace devo
