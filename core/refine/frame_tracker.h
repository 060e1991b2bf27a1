// Direct tracking of a frame against the newest keyframe (DSO's coarse tracker, solver
// neutral): the frame's pose relative to the keyframe and its affine exposure, coarse to fine
// over the frame's pyramid, against the keyframe's points at their current inverse depths,
// started from a guess (the pose network's motion) and a few rotation hypotheses about it.
// The Ceres implementation is MakeCeresTracker (refine/ceres/).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/geometry/se3.h"
#include "core/refine/keyframe_data.h"

namespace devo {

struct TrackOptions {
  bool enabled = true;     ///< false: frames between keyframes take the pose network's chain
  int levels = 3;          ///< pyramid levels (each halves the image)
  int max_iterations = 8;  ///< per level
  double huber = 9;        ///< Huber threshold (grey levels)
  /// Rotation hypotheses on the coarsest level before the solve: yaw every degree up to this
  /// either way and pitch -1, 0, +1 deg about the guess (DSO tries motion hypotheses the same
  /// way); the cheapest is taken if it beats the guess by 2 %. 0: the guess only.
  double search_deg = 4;
  double min_inlier_share = 0.2;  ///< below it (share of pattern pixels under huber): failed
  int min_points = 20;            ///< fewer points seen at the finest level: failed
  double max_exposure_log = 1.0;  ///< |log(a / a_guess)| above it: failed (a degenerate gain)
  /// Track against the points of every window keyframe moved into the newest (DSO), not the
  /// newest keyframe's own alone (the odometry builds that reference: tracking_reference.h).
  bool window_points = true;
};

struct TrackResult {
  bool ok = false;
  Pose keyframe_from_frame = Pose::Identity();
  double a = 1, b = 0;  ///< the frame's exposure (I = a R + b), on the keyframe's scale
  double rmse = 0;      ///< grey levels, residuals clamped at huber, finest level
  double cost = 0;      ///< mean Huber cost per residual at the finest level (what ranks starts)
  double inlier_share = 0;
  int points = 0;                                   ///< points seen at the finest level
  double search_yaw_deg = 0, search_pitch_deg = 0;  ///< the hypothesis taken ((0,0): the guess)
  int start = 0;  ///< the start the solve took: 0 the guess, i alternatives[i - 1]
  std::string message;
};

class FrameTracker {
 public:
  virtual ~FrameTracker() = default;
  /// Tracks `frame` (its pyramid, at least options.levels deep) against keyframe `kf` of
  /// exposure (kf_a, kf_b), from the guess `keyframe_from_frame` and exposure (a, b).
  /// `alternatives` are more starting poses (constant velocity across skipped frames, say):
  /// each is costed on the coarsest level beside the guess and the cheapest starts the solve
  /// (one seeing at least half the points the guess sees). Where the rotation search
  /// (options.search_deg) moves that start, the unmoved start is solved too, and its end is
  /// returned where its final `cost` is clearly (2 %) lower than the hypothesis' end.
  virtual TrackResult Track(const KeyframeData& kf, double kf_a, double kf_b,
                            const std::vector<PyramidLevel>& frame, const Pose& keyframe_from_frame,
                            double a, double b, const std::vector<Pose>& alternatives) const = 0;
  /// From the guess alone.
  TrackResult Track(const KeyframeData& kf, double kf_a, double kf_b,
                    const std::vector<PyramidLevel>& frame, const Pose& keyframe_from_frame,
                    double a, double b) const {
    return Track(kf, kf_a, kf_b, frame, keyframe_from_frame, a, b, {});
  }
};

std::unique_ptr<FrameTracker> MakeCeresTracker(const TrackOptions& options);

}  // namespace devo
