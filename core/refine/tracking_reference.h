// The reference a frame is tracked against (DSO's coarse tracker): the newest keyframe's image
// with the points of every keyframe of the window, at their refined inverse depths, moved into
// it. Points refined over several windows carry better depth than the newest keyframe's own,
// which have had one solve (a network's depth on frames unlike its training set is far off),
// and there are several times as many. Solver-free.
#pragma once

#include <memory>
#include <vector>

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/se3.h"
#include "core/refine/keyframe_data.h"

namespace devo {

struct ReferenceKeyframe {
  const KeyframeData* data = nullptr;
  Pose world_from_cam = Pose::Identity();
};

/// The newest keyframe (last of `window`, at level-0 camera `camera`) with the points of every
/// keyframe of the window projected into it: inside the image with the pattern's margin, in
/// front, one point per `cell_px` x `cell_px` block (the nearest: a z-buffer), its pattern's grey
/// levels read from the newest image. The pyramid is shared with the newest keyframe.
/// With `occlusion_threshold` > 0, an older keyframe's point is left out where the newest
/// keyframe's depth map has no depth or disagrees with the point's depth z by more than that
/// (|z - d| / (z + d), the window's test): hidden there (a car passing in front), its pattern
/// would be read off whatever hides it.
std::shared_ptr<KeyframeData> BuildTrackingReference(const std::vector<ReferenceKeyframe>& window,
                                                     const PinholeCamera& camera, int cell_px,
                                                     double occlusion_threshold = 0);

}  // namespace devo
