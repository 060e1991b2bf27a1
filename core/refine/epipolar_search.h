// Depth of a new keyframe's points by a search along their epipolar lines in the keyframe
// before it (DSO's immature-point tracking, done once when the keyframe enters). A single-image
// network's depth can be far off (a third on frames unlike its training set: pixels, not a
// fraction of one, along the line), beyond the basin of the window's Gauss-Newton solve, which
// then keeps it. The search scans the network's interval, rho_prior +- k sigma_rho, at half a
// pixel a step, and moves the point's inverse depth (not its prior) to the best match where
// that match is clear. Solver-free.
#pragma once

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/se3.h"
#include "core/refine/keyframe_data.h"

namespace devo {

struct EpipolarOptions {
  double sigmas = 2;          ///< the interval searched: rho_prior +- sigmas x sigma_rho
  double min_rho = 1.0 / 80;  ///< its near end is at least this (1/m: 80 m)
  int max_steps = 200;        ///< samples along the line at most (half a pixel apart)
  double max_residual = 9;    ///< the best match's rms pattern residual (grey levels) at most
  double min_quality = 2;     ///< the second best (2 px away or more) costs this x the best
  /// Lines shorter than this (pixels over the interval) are not searched: a pixel's error
  /// there moves rho by (interval) / length, no better than the prior (2 sigmas / 8 px: sigma/2)
  double min_length_px = 8;
};

struct EpipolarStats {
  int searched = 0;   ///< points whose line lay (partly) inside the target
  int moved = 0;      ///< points given the match's inverse depth
  int ambiguous = 0;  ///< a second match as good (repeated texture) or none good: unchanged
};

/// Searches each point of `host` (exposure a_h, b_h: I = a R + b) in `target` (level 0, CV_32FC3
/// grey and gradients, exposure a_t, b_t) at `target_from_host` (camera: level 0 of both).
EpipolarStats SearchPointDepths(KeyframeData* host, double a_h, double b_h,
                                const PyramidLevel& target, double a_t, double b_t,
                                const Pose& target_from_host, const EpipolarOptions& options = {});

}  // namespace devo
