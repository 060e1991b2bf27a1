#include <fmt/format.h>

#include "core/eval/report.h"

namespace devo {
namespace {

void AppendBins(fmt::memory_buffer& b, const KittiSummary& s) {
  if (!s.per_length.empty()) {
    fmt::format_to(std::back_inserter(b), "  {:>12}  {:>9}  {:>16}  {:>8}\n", "length [m]",
                   "t_err [%]", "r_err [deg/100m]", "segments");
    for (const auto& bin : s.per_length) {
      fmt::format_to(std::back_inserter(b), "  {:>12g}  {:>9.4f}  {:>16.4f}  {:>8}\n", bin.key,
                     bin.t_err_percent, bin.r_err_deg_per_100m, bin.segments);
    }
  }
  if (!s.per_speed.empty()) {
    fmt::format_to(std::back_inserter(b), "  {:>12}  {:>9}  {:>16}  {:>8}\n", "speed [km/h]",
                   "t_err [%]", "r_err [deg/100m]", "segments");
    for (const auto& bin : s.per_speed) {
      fmt::format_to(std::back_inserter(b), "  {:>12.1f}  {:>9.4f}  {:>16.4f}  {:>8}\n",
                     bin.key * 3.6, bin.t_err_percent, bin.r_err_deg_per_100m, bin.segments);
    }
  }
}

std::string KittiLine(const KittiSummary& s, bool standard) {
  if (s.segments == 0) return "n/a (no segment)";
  return fmt::format("t_err {:.4f} %   r_err {:.4f} deg/100m   ({} segments{})", s.t_err_percent,
                     s.r_err_deg_per_100m, s.segments, standard ? "" : ", NON-STANDARD lengths");
}

}  // namespace

std::string SequenceReportText(const SequenceEvaluation& e) {
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  fmt::format_to(out, "sequence {}: {} matched poses (by {}), ground-truth path {:.1f} m\n", e.name,
                 e.frames, ToString(e.match), e.gt_path_length_m);
  fmt::format_to(out, "  estimate      {}\n  ground truth  {}\n", e.est_path, e.gt_path);
  fmt::format_to(out, "  alignment     {}", ToString(e.align_mode));
  if (e.align_mode == AlignMode::kSim3 || e.align_mode == AlignMode::kScale) {
    fmt::format_to(out, " (scale {:.6f})", e.alignment.scale);
  }
  fmt::format_to(out, "\n");
  const auto& k = e.kitti_options;
  fmt::format_to(
      out, "  KITTI devkit  {}  [{}]\n", KittiLine(e.kitti, k.IsStandard()),
      k.precision == Precision::kFloat ? "float arithmetic, as the devkit" : "double arithmetic");
  fmt::format_to(
      out, "  ATE  [m]      rmse {:.6f}  mean {:.6f}  median {:.6f}  std {:.6f}  max {:.6f}\n",
      e.ate.rmse, e.ate.mean, e.ate.median, e.ate.std, e.ate.max);
  fmt::format_to(out, "  RPE  (delta {} frame{}, {} pairs)\n", e.rpe_delta_frames,
                 e.rpe_delta_frames == 1 ? "" : "s", e.rpe_translation.count);
  fmt::format_to(out, "    trans [m]   rmse {:.6f}  mean {:.6f}  median {:.6f}  max {:.6f}\n",
                 e.rpe_translation.rmse, e.rpe_translation.mean, e.rpe_translation.median,
                 e.rpe_translation.max);
  fmt::format_to(out, "    rot [deg]   rmse {:.6f}  mean {:.6f}  median {:.6f}  max {:.6f}\n",
                 e.rpe_rotation.rmse, e.rpe_rotation.mean, e.rpe_rotation.median,
                 e.rpe_rotation.max);
  fmt::format_to(
      out,
      "  snippet ATE   {:.6f} +- {:.6f} m  ({}-frame snippets, per-snippet scale, {} snippets; "
      "SfMLearner metric, not the KITTI one)\n",
      e.snippet_ate.mean_m, e.snippet_ate.std_m, e.snippet_ate.snippet_frames,
      e.snippet_ate.snippets);
  AppendBins(b, e.kitti);
  for (const auto& note : e.notes) fmt::format_to(out, "  note: {}\n", note);
  return fmt::to_string(b);
}

std::string PooledReportText(const std::vector<SequenceEvaluation>& sequences,
                             const KittiSummary& pooled) {
  fmt::memory_buffer b;
  auto out = std::back_inserter(b);
  const bool standard = sequences.empty() || sequences.front().kitti_options.IsStandard();
  fmt::format_to(out, "\n{:<10} {:>8} {:>10} {:>14} {:>10} {:>10}\n", "sequence", "poses",
                 "t_err [%]", "r_err [deg/100m]", "segments", "ATE [m]");
  for (const auto& s : sequences) {
    const bool has = s.kitti.segments > 0;
    fmt::format_to(out, "{:<10} {:>8} {:>10} {:>14} {:>10} {:>10.4f}\n", s.name, s.frames,
                   has ? fmt::format("{:.4f}", s.kitti.t_err_percent) : "n/a",
                   has ? fmt::format("{:.4f}", s.kitti.r_err_deg_per_100m) : "n/a",
                   s.kitti.segments, s.ate.rmse);
  }
  fmt::format_to(out, "pooled (mean over all segments, as the devkit): {}\n",
                 KittiLine(pooled, standard));
  AppendBins(b, pooled);
  return fmt::to_string(b);
}

}  // namespace devo
