#include "core/eval/ate_rpe.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "core/common/error.h"

namespace devo {

ErrorStats ComputeStats(std::vector<double> errors) {
  ErrorStats s;
  s.count = errors.size();
  if (errors.empty()) return s;
  const double n = static_cast<double>(errors.size());
  double sum = 0.0, sum_sq = 0.0;
  for (const double e : errors) {
    sum += e;
    sum_sq += e * e;
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  double var = 0.0;
  for (const double e : errors) var += (e - s.mean) * (e - s.mean);
  s.std = std::sqrt(var / n);
  std::sort(errors.begin(), errors.end());
  s.min = errors.front();
  s.max = errors.back();
  const size_t mid = errors.size() / 2;
  s.median = errors.size() % 2 == 1 ? errors[mid] : 0.5 * (errors[mid - 1] + errors[mid]);
  return s;
}

std::vector<double> AbsoluteTranslationErrors(const std::vector<Pose>& gt,
                                              const std::vector<Pose>& est) {
  DEVO_CHECK(gt.size() == est.size(), "ATE needs matched poses");
  std::vector<double> errors(gt.size());
  for (size_t i = 0; i < gt.size(); ++i) {
    errors[i] = (est[i].topRightCorner<3, 1>() - gt[i].topRightCorner<3, 1>()).norm();
  }
  return errors;
}

RpeErrors RelativePoseErrors(const std::vector<Pose>& gt, const std::vector<Pose>& est,
                             const std::vector<int64_t>& frames, int64_t delta) {
  DEVO_CHECK(gt.size() == est.size() && frames.size() == gt.size(), "RPE needs matched poses");
  DEVO_CHECK(delta > 0, "RPE delta must be positive");
  std::unordered_map<int64_t, size_t> index_of;
  for (size_t i = 0; i < frames.size(); ++i) index_of.emplace(frames[i], i);
  RpeErrors out;
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto it = index_of.find(frames[i] + delta);
    if (it == index_of.end()) continue;
    const size_t j = it->second;
    const Pose gt_rel = InverseRigid(gt[i]) * gt[j];
    const Pose est_rel = InverseRigid(est[i]) * est[j];
    const Pose e = InverseRigid(gt_rel) * est_rel;
    out.translation_m.push_back(e.topRightCorner<3, 1>().norm());
    out.rotation_deg.push_back(RotationAngleRad(e.topLeftCorner<3, 3>()) * 180.0 / M_PI);
  }
  return out;
}

SnippetAte ComputeSnippetAte(const std::vector<Pose>& gt, const std::vector<Pose>& est,
                             const std::vector<int64_t>& frames, int snippet_frames) {
  DEVO_CHECK(gt.size() == est.size() && frames.size() == gt.size(), "matched poses needed");
  DEVO_CHECK(snippet_frames >= 2, "a snippet has at least 2 frames");
  SnippetAte out;
  out.snippet_frames = snippet_frames;
  const size_t n = static_cast<size_t>(snippet_frames);
  std::vector<double> errors;
  for (size_t i = 0; i + n <= frames.size(); ++i) {
    if (frames[i + n - 1] - frames[i] != snippet_frames - 1) continue;  // not consecutive
    const Pose gt0_inv = InverseRigid(gt[i]);
    const Pose est0_inv = InverseRigid(est[i]);
    Eigen::Matrix3Xd g(3, snippet_frames), p(3, snippet_frames);
    for (size_t k = 0; k < n; ++k) {
      g.col(static_cast<Eigen::Index>(k)) = (gt0_inv * gt[i + k]).topRightCorner<3, 1>();
      p.col(static_cast<Eigen::Index>(k)) = (est0_inv * est[i + k]).topRightCorner<3, 1>();
    }
    const double denom = p.squaredNorm();
    const double scale = denom > 0.0 ? (g.array() * p.array()).sum() / denom : 0.0;
    errors.push_back(std::sqrt((scale * p - g).squaredNorm()) / static_cast<double>(n));
  }
  const ErrorStats stats = ComputeStats(errors);
  out.snippets = stats.count;
  out.mean_m = stats.mean;
  out.std_m = stats.std;
  return out;
}

}  // namespace devo
