#include <nlohmann/json.hpp>

#include "core/eval/report.h"

namespace devo {
namespace {

using nlohmann::json;

json Bins(const std::vector<KittiBin>& bins, const char* key_name, bool speed) {
  json out = json::array();
  for (const auto& b : bins) {
    json j{{key_name, b.key},
           {"t_err_percent", b.t_err_percent},
           {"r_err_deg_per_100m", b.r_err_deg_per_100m},
           {"segments", b.segments}};
    if (speed) j["speed_km_per_h"] = b.key * 3.6;
    out.push_back(j);
  }
  return out;
}

json Summary(const KittiSummary& s) {
  json j{{"segments", s.segments},
         {"t_err_percent", nullptr},
         {"r_err_deg_per_100m", nullptr},
         {"per_length", Bins(s.per_length, "length_m", false)},
         {"per_speed", Bins(s.per_speed, "speed_m_per_s", true)}};
  if (s.segments > 0) {
    j["t_err_percent"] = s.t_err_percent;
    j["r_err_deg_per_100m"] = s.r_err_deg_per_100m;
  }
  return j;
}

json Stats(const ErrorStats& s, const std::string& prefix, const std::string& unit) {
  return json{{prefix + "rmse" + unit, s.rmse},     {prefix + "mean" + unit, s.mean},
              {prefix + "median" + unit, s.median}, {prefix + "std" + unit, s.std},
              {prefix + "min" + unit, s.min},       {prefix + "max" + unit, s.max}};
}

json Sequence(const SequenceEvaluation& e) {
  json rotation = json::array();
  for (int r = 0; r < 3; ++r) {
    rotation.push_back(
        {e.alignment.rotation(r, 0), e.alignment.rotation(r, 1), e.alignment.rotation(r, 2)});
  }
  json kitti = Summary(e.kitti);
  kitti["standard"] = e.kitti_options.IsStandard();
  kitti["lengths_m"] = e.kitti_options.lengths_m;
  kitti["step_frames"] = e.kitti_options.step_frames;
  kitti["precision"] = e.kitti_options.precision == Precision::kFloat ? "float" : "double";

  json ate = Stats(e.ate, "", "_m");
  ate["poses"] = e.ate.count;
  json rpe = Stats(e.rpe_translation, "trans_", "_m");
  rpe.update(Stats(e.rpe_rotation, "rot_", "_deg"));
  rpe["delta_frames"] = e.rpe_delta_frames;
  rpe["pairs"] = e.rpe_translation.count;

  return json{
      {"name", e.name},
      {"gt", e.gt_path},
      {"est", e.est_path},
      {"frames", e.frames},
      {"gt_poses", e.gt_poses},
      {"est_poses", e.est_poses},
      {"match", ToString(e.match)},
      {"gt_path_length_m", e.gt_path_length_m},
      {"alignment",
       {{"mode", std::string(ToString(e.align_mode))},
        {"scale", e.alignment.scale},
        {"rotation", rotation},
        {"translation",
         {e.alignment.translation.x(), e.alignment.translation.y(), e.alignment.translation.z()}}}},
      {"kitti", kitti},
      {"ate", ate},
      {"rpe", rpe},
      {"snippet_ate",
       {{"snippet_frames", e.snippet_ate.snippet_frames},
        {"snippets", e.snippet_ate.snippets},
        {"mean_m", e.snippet_ate.mean_m},
        {"std_m", e.snippet_ate.std_m}}},
      {"notes", e.notes}};
}

}  // namespace

std::string SequenceReportJson(const SequenceEvaluation& evaluation) {
  return Sequence(evaluation).dump(2) + "\n";
}

std::string MultiReportJson(const std::vector<SequenceEvaluation>& sequences,
                            const KittiSummary& pooled) {
  json seqs = json::object();
  for (const auto& s : sequences) seqs[s.name] = Sequence(s);
  json out{{"sequences", seqs}, {"pooled", Summary(pooled)}};
  if (!sequences.empty()) {
    out["pooled"]["standard"] = sequences.front().kitti_options.IsStandard();
  }
  return out.dump(2) + "\n";
}

}  // namespace devo
