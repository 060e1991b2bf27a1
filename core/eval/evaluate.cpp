#include "core/eval/evaluate.h"

#include <fmt/format.h>

#include <algorithm>

#include "core/common/error.h"

namespace devo {
namespace {

std::string JoinLengths(const std::vector<double>& lengths) {
  std::string out;
  for (const double l : lengths) out += (out.empty() ? "" : ",") + fmt::format("{:g}", l);
  return out;
}

}  // namespace

SequenceEvaluation EvaluateSequence(const Trajectory& gt, const Trajectory& est,
                                    const EvalOptions& options, const std::string& name) {
  SequenceEvaluation r;
  r.name = name;
  r.gt_path = gt.source.string();
  r.est_path = est.source.string();
  r.gt_poses = gt.size();
  r.est_poses = est.size();
  r.kitti_options = options.kitti;
  r.align_mode = options.align;
  r.rpe_delta_frames = options.rpe_delta_frames;

  // Timestamps decide the matching only when neither side has a frame meaning: a TUM estimate
  // against a TUM ground truth. KITTI files are matched by line (or index).
  const bool by_timestamp = gt.has_timestamps() && est.has_timestamps() &&
                            !est.has_frame_indices() &&
                            (gt.size() != est.size() || gt.timestamps_s != est.timestamps_s);
  const Association a = Associate(gt, est, options.max_time_diff_s, by_timestamp);
  r.match = a.method;
  r.frames = a.gt.size();

  std::vector<Pose> est_matched;
  r.gt_matched.reserve(r.frames);
  est_matched.reserve(r.frames);
  for (size_t i = 0; i < r.frames; ++i) {
    r.gt_matched.push_back(gt.world_from_cam[a.gt[i]]);
    est_matched.push_back(est.world_from_cam[a.est[i]]);
  }

  try {
    r.alignment = ComputeAlignment(r.gt_matched, est_matched, options.align);
  } catch (const DataError& e) {
    throw IoError(est.source, 0,
                  fmt::format("cannot align onto {}: {}", gt.source.string(), e.what()));
  }
  r.est_aligned = ApplyAlignment(r.alignment, est_matched);

  // KITTI devkit metric: distances along the full ground truth when frames are indexed.
  const std::vector<Pose>& gt_seq =
      a.method == MatchMethod::kIndex ? gt.world_from_cam : r.gt_matched;
  r.segments = ComputeSegmentErrors(gt_seq, a.frames, r.est_aligned, options.kitti);
  r.kitti = SummarizeSegments(r.segments, options.kitti);
  Trajectory gt_traj;
  gt_traj.world_from_cam = gt_seq;
  r.gt_path_length_m = gt_traj.PathLength();
  if (!options.kitti.IsStandard()) {
    r.notes.push_back(fmt::format(
        "non-standard KITTI segments (lengths {} m, step {} frames): not comparable with "
        "figures computed with the devkit's 100..800 m",
        JoinLengths(options.kitti.lengths_m), options.kitti.step_frames));
  }
  if (r.segments.empty()) {
    const double shortest =
        *std::min_element(options.kitti.lengths_m.begin(), options.kitti.lengths_m.end());
    r.notes.push_back(fmt::format(
        "the ground-truth path is {:.1f} m long, shorter than the shortest segment ({:g} m): no "
        "KITTI segment, so no t_err/r_err{}",
        r.gt_path_length_m, shortest,
        options.kitti.IsStandard()
            ? "; --segment-lengths 10,20,30,40,50 gives a non-standard figure"
            : ""));
  }

  r.ate = ComputeStats(AbsoluteTranslationErrors(r.gt_matched, r.est_aligned));
  const RpeErrors rpe =
      RelativePoseErrors(r.gt_matched, r.est_aligned, a.frames, options.rpe_delta_frames);
  r.rpe_translation = ComputeStats(rpe.translation_m);
  r.rpe_rotation = ComputeStats(rpe.rotation_deg);
  if (rpe.translation_m.empty()) {
    r.notes.push_back(
        fmt::format("no pose pair is {} frames apart: no RPE", options.rpe_delta_frames));
  }
  // The snippet ATE aligns each snippet itself: it is computed on the unaligned estimate.
  r.snippet_ate = ComputeSnippetAte(r.gt_matched, est_matched, a.frames, options.snippet_frames);
  if (a.method == MatchMethod::kTimestamp) {
    r.notes.push_back(fmt::format("matched {} of {} estimated poses by timestamp (max {} s apart)",
                                  r.frames, est.size(), options.max_time_diff_s));
  }
  return r;
}

KittiSummary PoolKitti(const std::vector<SequenceEvaluation>& sequences,
                       const KittiMetricOptions& options) {
  std::vector<SegmentError> all;
  for (const auto& s : sequences) all.insert(all.end(), s.segments.begin(), s.segments.end());
  return SummarizeSegments(all, options);
}

}  // namespace devo
