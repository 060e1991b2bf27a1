// The KITTI odometry devkit metric (evaluate_odometry.cpp), reproduced exactly:
// segments start every 10th frame, lengths 100..800 m measured along the ground truth, and per
// segment E = inv(inv(Pe_f) Pe_l) (inv(Pg_f) Pg_l); t_err = |t(E)| / len, r_err = angle(E) / len.
// The devkit accumulates distances and computes the errors in float; that is the default here,
// double precision is offered as an option.
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry/se3.h"

namespace devo {

enum class Precision { kFloat, kDouble };

struct KittiMetricOptions {
  /// Segment lengths in metres; the devkit's 100..800 m unless the user chose others.
  std::vector<double> lengths_m = {100, 200, 300, 400, 500, 600, 700, 800};
  int step_frames = 10;           ///< a segment starts at every step_frames-th frame
  double frame_interval_s = 0.1;  ///< for the devkit's speed = len / (0.1 * frames)
  Precision precision = Precision::kFloat;

  /// True for the devkit's own lengths (figures comparable with the KITTI leaderboard).
  bool IsStandard() const;
};

struct SegmentError {
  int64_t first_frame = 0;
  int64_t last_frame = 0;
  double r_err_rad_per_m = 0.0;
  double t_err_m_per_m = 0.0;
  double length_m = 0.0;
  double speed_m_per_s = 0.0;
};

/// Mean errors of the segments that fall in one bin (a length, or a speed).
struct KittiBin {
  double key = 0.0;  ///< the length (m) or the speed (m/s) of the bin
  double t_err_percent = 0.0;
  double r_err_deg_per_100m = 0.0;
  int segments = 0;
};

struct KittiSummary {
  int segments = 0;
  double t_err_percent = 0.0;        ///< meaningful only when segments > 0
  double r_err_deg_per_100m = 0.0;   ///< meaningful only when segments > 0
  std::vector<KittiBin> per_length;  ///< bins with >= 3 segments, as the devkit writes them
  std::vector<KittiBin> per_speed;   ///< 2, 4, ..., 24 m/s bins (+-2 m/s), >= 3 segments
};

/// Segment errors of one sequence.
/// `gt` holds every ground-truth frame (frame f is gt[f]); `frames` lists the frames that
/// have an estimate (strictly increasing) and `est` their poses, est[i] for frames[i].
/// With every frame present this is exactly the devkit; with frames missing (an indexed
/// estimate), segments whose first frame is missing are skipped and the last frame is the
/// first present frame beyond the length.
std::vector<SegmentError> ComputeSegmentErrors(const std::vector<Pose>& gt,
                                               const std::vector<int64_t>& frames,
                                               const std::vector<Pose>& est,
                                               const KittiMetricOptions& options);

/// The devkit's figures over a set of segments (one sequence, or several pooled: a mean over
/// all their segments, not a mean of per-sequence means).
KittiSummary SummarizeSegments(const std::vector<SegmentError>& segments,
                               const KittiMetricOptions& options);

}  // namespace devo
