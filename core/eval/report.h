// `devo eval` results as text for people and as JSON for scripts.
//
// JSON keys are stable (scripts rely on them): one sequence is an object with `frames`,
// `alignment.{mode,scale,rotation,translation}`, `kitti.{t_err_percent,r_err_deg_per_100m,
// segments,...}` (the two figures null without a segment), `ate.{rmse_m,mean_m,median_m,
// max_m,...}`, `rpe.{delta_frames,trans_rmse_m,rot_rmse_deg,...}`, `snippet_ate.{...}`,
// `notes`. Several sequences: `{"sequences": {"09": {...}, "10": {...}}, "pooled": {...}}`.
#pragma once

#include <string>
#include <vector>

#include "core/eval/evaluate.h"

namespace devo {

std::string SequenceReportJson(const SequenceEvaluation& evaluation);
std::string MultiReportJson(const std::vector<SequenceEvaluation>& sequences,
                            const KittiSummary& pooled);

std::string SequenceReportText(const SequenceEvaluation& evaluation);
std::string PooledReportText(const std::vector<SequenceEvaluation>& sequences,
                             const KittiSummary& pooled);

}  // namespace devo
