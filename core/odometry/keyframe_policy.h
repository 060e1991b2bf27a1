// When a frame becomes a keyframe, by what the image says (DSO): the mean optical flow of the
// newest keyframe's points under the frame's motion, the same flow without the rotation (only
// translation creates parallax, which new depth needs), and the exposure change; each as a
// share of its threshold, a keyframe when the shares add up to 1 or more. Also a keyframe at
// least every max_gap frames, and after a frame whose tracking error doubled against the
// first frame tracked on the same keyframe.
#pragma once

#include "core/config/run_config.h"
#include "core/geometry/pinhole_camera.h"
#include "core/geometry/se3.h"
#include "core/refine/keyframe_data.h"

namespace devo {

struct PointFlow {
  double flow_px = 0, flow_t_px = 0;  ///< root-mean-square shift of the points, pixels
  int points = 0;
};

/// Flow of the keyframe's points (at their network depth) under frame_from_keyframe.
PointFlow ComputePointFlow(const KeyframeData& keyframe, const PinholeCamera& camera,
                           const Pose& frame_from_keyframe);

/// The sum of the three shares (a keyframe when >= 1).
double KeyframeScore(const PointFlow& flow, double log_exposure_ratio, const PinholeCamera& camera,
                     const KeyframeOptions& options);

}  // namespace devo
