// Sliding-window refinement of keyframe poses, solver-neutral: the odometry builds a
// RefineProblem (keyframes with their points and pyramids, initial poses and brightness,
// relative-pose priors from the pose network, the marginalisation prior of the keyframes that
// left) and a WindowRefiner improves it in place. The Ceres implementation lives in
// refine/ceres/ (MakeCeresRefiner).
//
// Model (direct, D3VO-like): each keyframe i has world_from_cam T_i and an affine exposure
// (a_i, b_i) so that I_i = a_i R + b_i for scene radiance R. A point p of host h with inverse
// depth rho seen in target t gives the photometric residual (8-pixel pattern)
//   r = I_t(pi(T_t^-1 T_h X(p, rho))) - (a_t / a_h)(I_h(p) - b_h) - b_t
// under a Huber loss; rho is a variable (eliminated by the Schur complement) with a prior
// rho_0 = 1 / D_h(p) weighted by the network's depth uncertainty; optionally the
// depth-consistency residual r_d = w_d (z_t - D_t(p')) / (z_t + D_t(p')); consecutive
// keyframes carry a prior towards the pose network's relative pose. When the oldest keyframe
// leaves (marginalize_front) its points and states are marginalised into a Gaussian prior on
// the keyframes that stay (marginalization.h). The gauge: without a prior, the oldest
// keyframe's pose and exposure are constant; with one, the prior holds it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/se3.h"
#include "core/refine/keyframe_data.h"
#include "core/refine/marginalization.h"

namespace devo {

struct RefineOptions {
  int max_iterations = 3;  ///< Levenberg-Marquardt iterations per pyramid level
  int threads = 1;
  bool optimize_depth = true;     ///< inverse depths as variables (under the network's prior)
  int cell_px = 24;               ///< one point per cell x cell block (highest gradient)
  int pyramid_levels = 1;         ///< coarse-to-fine levels of the window solve
  double gradient_threshold = 8;  ///< minimum gradient magnitude (grey levels per pixel)
  double huber = 9;               ///< Huber threshold of photometric residuals (grey levels)
  /// Photometric noise sigma (grey levels) dividing those residuals against the priors;
  /// 0: estimated per window (1.4826 x median |r| at the initial poses), so that the images
  /// weigh against the inverse-depth priors as their noise says; 1: unnormalised.
  double photometric_sigma = 0;
  double depth_weight = 0;          ///< w_d of the relative depth residual (0: none)
  double depth_prior_weight = 1;    ///< multiplies (rho - rho_0) / sigma_rho
  double prior_rotation_deg = 0.5;  ///< sigma of the relative-pose prior (rotation)
  double prior_translation_m = 0.1;
  double occlusion_threshold = 0.15;  ///< skip a (point, target) pair whose depths disagree more
  double max_depth_m = 80;            ///< points farther than this are not used
  bool marginalize = true;  ///< keyframes leaving the window become a prior (else dropped)
  /// A new keyframe's points start at the depth their epipolar search in the keyframe before
  /// finds (epipolar_search.h; the odometry runs it), not the network's (network depth only).
  bool epipolar_search = true;

  PointOptions points() const {
    PointOptions p;
    p.cell_px = cell_px;
    p.gradient_threshold = gradient_threshold;
    p.max_depth_m = max_depth_m;
    return p;
  }
};

struct RefineFrame {
  size_t id = 0;          ///< frame index (names the keyframe in the marginalisation prior)
  cv::Mat grey;           ///< CV_32FC1, grey levels 0..255
  cv::Mat depth_m;        ///< CV_32FC1 at the image size (0 = none/sky)
  cv::Mat uncertainty_m;  ///< CV_32FC1, standard deviation of depth (may be empty)
  /// Points and pyramid, built once when the keyframe entered (built from the above when
  /// null); the window writes the refined inverse depths back into its points.
  std::shared_ptr<KeyframeData> data;
  Pose world_from_cam = Pose::Identity();
  double a = 1.0, b = 0.0;  ///< exposure: I = a R + b
  /// Pose network's prev_keyframe_from_this (prior to the previous frame in the window);
  /// unused for the first frame.
  Pose prior_prev_from_this = Pose::Identity();
  bool has_prior = false;
};

struct RefineProblem {
  PinholeCamera camera;             ///< intrinsics at the images' size
  std::vector<RefineFrame> frames;  ///< oldest first
  /// After the solve, frames[0] leaves: its points and states are marginalised into `prior`.
  bool marginalize_front = false;
  /// In: the prior from earlier marginalisations (on keyframes of this window). Out: the
  /// prior the next window starts from (unchanged unless the front was marginalised).
  MarginalPrior prior;
};

struct RefineSummary {
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  bool usable = false;  ///< false: the poses were left as they came
  int points = 0, photometric_residuals = 0, depth_residuals = 0;
  int prior_rows = 0;         ///< rows of the marginalisation prior the window started with
  bool marginalized = false;  ///< the front keyframe was marginalised into the prior
  double seconds = 0;
  std::string message;
};

class WindowRefiner {
 public:
  virtual ~WindowRefiner() = default;
  /// Refines poses, exposures and inverse depths of `problem` in place.
  virtual RefineSummary Refine(RefineProblem* problem) = 0;
};

std::unique_ptr<WindowRefiner> MakeCeresRefiner(const RefineOptions& options);

}  // namespace devo
