// Absolute and relative trajectory errors as evo computes them, and the SfMLearner/Monodepth2
// "5-frame snippet ATE" under its own name.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry/se3.h"

namespace devo {

/// Statistics of a set of non-negative errors.
struct ErrorStats {
  size_t count = 0;
  double rmse = 0.0, mean = 0.0, median = 0.0, std = 0.0, min = 0.0, max = 0.0;
};

/// rmse = sqrt(mean e^2), std is the population standard deviation (numpy's default).
/// An empty set gives count 0 and zeros.
ErrorStats ComputeStats(std::vector<double> errors);

/// ATE: per-pose |t_est_i - t_gt_i| (metres) of matched (already aligned) poses.
std::vector<double> AbsoluteTranslationErrors(const std::vector<Pose>& gt,
                                              const std::vector<Pose>& est);

struct RpeErrors {
  std::vector<double> translation_m;
  std::vector<double> rotation_deg;
};

/// RPE over `delta` frames: for each pair (i, j) of matched poses with frames[j] - frames[i] ==
/// delta, E = inv(inv(Q_i) Q_j) inv(P_i) P_j (Q ground truth, P estimate); the norm of its
/// translation and its rotation angle.
RpeErrors RelativePoseErrors(const std::vector<Pose>& gt, const std::vector<Pose>& est,
                             const std::vector<int64_t>& frames, int64_t delta);

struct SnippetAte {
  int snippet_frames = 5;
  size_t snippets = 0;
  double mean_m = 0.0;
  double std_m = 0.0;
};

/// The SfMLearner snippet ATE: for every run of `snippet_frames` consecutive frames, both
/// trajectories are expressed relative to the run's first pose, the estimate is scaled by
/// s = sum(gt . est) / sum(est . est), and the error is sqrt(sum |s est - gt|^2) / N
/// (N = snippet_frames, outside the root). Mean and population std over all runs.
SnippetAte ComputeSnippetAte(const std::vector<Pose>& gt, const std::vector<Pose>& est,
                             const std::vector<int64_t>& frames, int snippet_frames);

}  // namespace devo
