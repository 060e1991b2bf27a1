// Sliding-window refinement of keyframe poses, solver-neutral: the odometry builds a
// RefineProblem (keyframes with image, depth and uncertainty, initial poses and brightness,
// relative-pose priors from the pose network) and a WindowRefiner improves it in place.
// The Ceres implementation lives in refine/ceres/ (MakeCeresRefiner).
//
// Model (direct, DSO-like): each keyframe i has world_from_cam T_i and an affine exposure
// (a_i, b_i) so that I_i = a_i R + b_i for scene radiance R. A point p of host h with
// inverse depth rho seen in target t gives the photometric residual (8-pixel pattern)
//   r = I_t(pi(T_t^-1 T_h X(p, rho))) - (a_t / a_h)(I_h(p) - b_h) - b_t
// under a Huber loss, and the depth-consistency residual
//   r_d = w_d (z_t - D_t(p')) / (z_t + D_t(p'))
// of the point's depth in t against t's depth map; optionally rho is a variable with a prior
// rho_0 = 1 / D_h(p) weighted by the depth uncertainty; consecutive keyframes carry a prior
// towards the pose network's relative pose. With `depth_scale`, each keyframe's depth map is
// trusted up to its own scale exp(s_i) (a monocular network's depth is consistent within a
// frame more than across frames): X = exp(s_h) ray / rho, D_t becomes exp(s_t) D_t, and s_i
// has a prior (see RefineOptions::depth_scale). The gauge is fixed on purpose: the oldest
// keyframe's pose, exposure and depth scale are constant.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/se3.h"

namespace devo {

struct RefineOptions {
  int max_iterations = 10;
  int threads = 1;
  bool optimize_depth = false;  ///< inverse depths of the selected points as variables
  int cell_px = 24;             ///< one point per cell x cell block (highest gradient)
  int pyramid_levels = 2;       ///< coarse-to-fine levels (each halves the images)
  /// Before the solve, the newest keyframe's rotation relative to the previous one is tried
  /// at offsets of yaw (every 1 deg up to this many degrees either way) and pitch (+-1 deg)
  /// on the coarsest level, and the solve starts from the lowest photometric cost (DSO's
  /// tracker tries motion hypotheses in the same way). 0: off.
  double init_search_deg = 4;
  double gradient_threshold = 8;  ///< minimum gradient magnitude (grey levels per pixel)
  double huber = 9;               ///< Huber threshold of photometric residuals (grey levels)
  /// Photometric noise sigma (grey levels) dividing those residuals against the priors;
  /// 0: estimated per window (1.4826 x median |r| at the initial poses); 1: unnormalised.
  double photometric_sigma = 1;
  double depth_weight = 50;         ///< w_d of the relative depth residual
  double depth_prior_weight = 1;    ///< multiplies (rho - rho_0) / sigma_rho
  double prior_rotation_deg = 0.5;  ///< sigma of the relative-pose prior (rotation)
  double prior_translation_m = 0.1;
  double occlusion_threshold = 0.15;  ///< skip a (point, target) pair whose depths disagree more
  double max_depth_m = 80;            ///< points farther than this are not used
  /// A log-scale variable per keyframe's depth map: "off" (constant), "window" (prior towards
  /// the network's scale, 0; the gauge's depth at 0) or "chained" (prior towards the value the
  /// keyframe starts with, which the odometry hands on from keyframe to keyframe and window to
  /// window, as a monocular map carries its scale).
  std::string depth_scale = "off";
  double depth_scale_prior = 0.1;  ///< sigma of the log-scale prior
};

struct RefineFrame {
  cv::Mat grey;           ///< CV_32FC1, grey levels 0..255
  cv::Mat depth_m;        ///< CV_32FC1 at the image size (0 = none/sky)
  cv::Mat uncertainty_m;  ///< CV_32FC1, standard deviation of depth (may be empty)
  Pose world_from_cam = Pose::Identity();
  double a = 1.0, b = 0.0;       ///< exposure: I = a R + b
  double log_depth_scale = 0.0;  ///< s: the depth in metres is exp(s) depth_m (with depth_scale)
  /// Pose network's prev_keyframe_from_this (prior to the previous frame in the window);
  /// unused for the first frame.
  Pose prior_prev_from_this = Pose::Identity();
  bool has_prior = false;
};

struct RefineProblem {
  PinholeCamera camera;             ///< intrinsics at the images' size
  std::vector<RefineFrame> frames;  ///< oldest first; frames[0] is the gauge
};

struct RefineSummary {
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  bool usable = false;  ///< false: the poses were left as they came
  int points = 0, photometric_residuals = 0, depth_residuals = 0;
  double seconds = 0;
  /// Rotation offset (degrees, of the newest keyframe about its predecessor) the
  /// initialisation search started the solve from; 0, 0: it kept the given start.
  double init_yaw_deg = 0, init_pitch_deg = 0;
  std::string message;
};

class WindowRefiner {
 public:
  virtual ~WindowRefiner() = default;
  /// Refines poses and exposures of `problem` (all but frames[0]) in place.
  virtual RefineSummary Refine(RefineProblem* problem) = 0;
};

std::unique_ptr<WindowRefiner> MakeCeresRefiner(const RefineOptions& options);

}  // namespace devo
