// `devo eval` as a library call: match, align, then every metric of evaluation.md on one
// sequence, and the devkit-style pooled figure over several.
#pragma once

#include <string>
#include <vector>

#include "core/eval/alignment.h"
#include "core/eval/association.h"
#include "core/eval/ate_rpe.h"
#include "core/eval/kitti_metric.h"
#include "core/geometry/trajectory.h"

namespace devo {

struct EvalOptions {
  AlignMode align = AlignMode::kNone;
  KittiMetricOptions kitti;
  int64_t rpe_delta_frames = 1;
  int snippet_frames = 5;
  /// Timestamp matching (TUM files) accepts pairs at most this far apart (evo's default).
  double max_time_diff_s = 0.01;
};

struct SequenceEvaluation {
  std::string name;
  std::string gt_path, est_path;
  size_t gt_poses = 0, est_poses = 0;
  size_t frames = 0;  ///< matched pose pairs: what every metric is computed on
  MatchMethod match = MatchMethod::kLine;
  double gt_path_length_m = 0.0;

  AlignMode align_mode = AlignMode::kNone;
  Sim3 alignment;  ///< estimate -> ground truth

  KittiMetricOptions kitti_options;
  std::vector<SegmentError> segments;
  KittiSummary kitti;

  ErrorStats ate;  ///< metres
  int64_t rpe_delta_frames = 1;
  ErrorStats rpe_translation;  ///< metres
  ErrorStats rpe_rotation;     ///< degrees
  SnippetAte snippet_ate;

  std::vector<std::string> notes;  ///< plain statements for the reader (short path, ...)

  std::vector<Pose> gt_matched;   ///< matched ground truth (for plots)
  std::vector<Pose> est_aligned;  ///< matched estimate after alignment (for plots)
};

/// Evaluates one estimate against its ground truth. Throws IoError/DataError on bad input
/// (length mismatch, degenerate alignment), naming the files.
SequenceEvaluation EvaluateSequence(const Trajectory& gt, const Trajectory& est,
                                    const EvalOptions& options, const std::string& name);

/// The devkit's pooled figure: the mean over the segments of all sequences.
KittiSummary PoolKitti(const std::vector<SequenceEvaluation>& sequences,
                       const KittiMetricOptions& options);

}  // namespace devo
