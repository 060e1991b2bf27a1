// Alignment of an estimated trajectory onto the ground truth before error metrics, as evo does
// it: Umeyama on the matched positions (estimate onto ground truth), then every estimated pose
// becomes R_i' = R R_i, t_i' = c R t_i + t.
#pragma once

#include <string_view>
#include <vector>

#include "core/geometry/se3.h"
#include "core/geometry/umeyama.h"

namespace devo {

enum class AlignMode { kNone, kSe3, kSim3, kScale };

/// "none", "se3", "sim3", "scale".
std::string_view ToString(AlignMode mode);
/// Inverse of ToString; throws ConfigError on an unknown name.
AlignMode ParseAlignMode(std::string_view name);

/// The transform that takes estimated positions onto ground-truth positions (identity for
/// kNone). `est` and `gt` are matched pose by pose. Throws DataError when degenerate.
Sim3 ComputeAlignment(const std::vector<Pose>& gt, const std::vector<Pose>& est, AlignMode mode);

/// Applies `s` to every pose: rotation R_i' = R R_i, translation t_i' = c R t_i + t.
std::vector<Pose> ApplyAlignment(const Sim3& s, const std::vector<Pose>& poses);

}  // namespace devo
