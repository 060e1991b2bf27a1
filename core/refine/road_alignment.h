// The road plane of a keyframe by direct alignment with the next keyframe: the road region's
// pixels are warped into the next keyframe by the plane-induced homography of their refined
// relative motion, H = R + t m^T with m = n / d (n the plane's unit normal, d its distance,
// both in the host camera), and m is solved for by photometric least squares, coarse to fine,
// with the pair's affine exposure free. The plane's distance is then in the units of the
// motion's translation, which is the scale a camera height is meant to fix; and every textured
// road pixel takes part, not only the window's sparse points (Song & Chandraker, CVPR 2014,
// combine the same dense plane cue with sparse ones for a driving camera's scale). Solver
// neutral; the implementation is Ceres (refine/ceres/).
#pragma once

#include "core/geometry/ground_plane.h"
#include "core/geometry/se3.h"
#include "core/refine/keyframe_data.h"

namespace devo {

struct RoadAlignmentOptions {
  int levels = 3;           ///< pyramid levels, coarse to fine (each halves the image)
  int max_iterations = 10;  ///< per level
  /// Heights costed on the coarsest level before the solve: the start's times
  /// exp(k hypothesis_step), k = -height_hypotheses..height_hypotheses; the cheapest starts it.
  int height_hypotheses = 8;
  double hypothesis_step = 0.05;
  double huber = 9;         ///< Huber threshold on a pixel's residual (grey levels)
  double min_gradient = 4;  ///< host pixels with a smaller gradient (grey levels a pixel) left out
  int max_pixels = 6000;    ///< per level; more are thinned by a stride
  /// A level's pixels are those that land this far inside the next keyframe at the level's
  /// start (level-0 pixels; halved a level).
  double margin_px = 8;
  /// Only pixels whose own depth (the keyframe's, level 0) puts them within this share of the
  /// start plane's height of it: kerbs, parked cars and walls in the road region otherwise
  /// pull the plane up. 0: no gate.
  double depth_gate = 0.1;
  int min_pixels = 200;           ///< fewer seen at the finest level: no plane
  double min_inlier_share = 0.5;  ///< of the pixels seen under huber at the finest level
  double max_tilt_deg = 5;        ///< the normal within this of the camera's down axis
  /// The motion's translation at least this share of the plane's distance: shorter baselines
  /// see too little of the plane's parallax (a stationary camera sees none).
  double min_baseline_share = 0.1;
};

/// The road plane in the host keyframe's camera from the host and the next keyframe (their
/// pyramids, exposures I = a R + b, and `target_from_host`), started from `start` (its normal
/// and height; found or not). `found` false, with the reason, when the solve fails or the
/// plane fails the options' tests. `inliers` counts the finest level's pixels under huber,
/// `points` the pixels seen there.
GroundPlane AlignRoadPlane(const KeyframeData& host, double host_a, double host_b,
                           const KeyframeData& target, double target_a, double target_b,
                           const Pose& target_from_host, const GroundPlane& start,
                           const RoadRegion& region, const RoadAlignmentOptions& options);

}  // namespace devo
