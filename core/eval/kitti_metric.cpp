#include "core/eval/kitti_metric.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/common/error.h"

namespace devo {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Distances along the ground truth, dist[0] = 0, in the precision T.
template <typename T>
std::vector<T> TrajectoryDistances(const std::vector<Pose>& gt) {
  std::vector<T> dist;
  dist.reserve(gt.size());
  dist.push_back(T(0));
  for (size_t i = 1; i < gt.size(); ++i) {
    const T dx = static_cast<T>(gt[i - 1](0, 3) - gt[i](0, 3));
    const T dy = static_cast<T>(gt[i - 1](1, 3) - gt[i](1, 3));
    const T dz = static_cast<T>(gt[i - 1](2, 3) - gt[i](2, 3));
    dist.push_back(dist[i - 1] + std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  return dist;
}

// The devkit's rotationError / translationError with its float (or our double) arithmetic.
// The pose products themselves are double in the devkit (its Matrix class is double).
template <typename T>
T RotationError(const Pose& e) {
  const T a = static_cast<T>(e(0, 0));
  const T b = static_cast<T>(e(1, 1));
  const T c = static_cast<T>(e(2, 2));
  const T d = static_cast<T>(0.5 * (a + b + c - 1.0));
  return std::acos(std::max(std::min(d, T(1)), T(-1)));
}

template <typename T>
T TranslationError(const Pose& e) {
  const T dx = static_cast<T>(e(0, 3));
  const T dy = static_cast<T>(e(1, 3));
  const T dz = static_cast<T>(e(2, 3));
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

template <typename T>
std::vector<SegmentError> Compute(const std::vector<Pose>& gt, const std::vector<int64_t>& frames,
                                  const std::vector<Pose>& est, const KittiMetricOptions& o) {
  const std::vector<T> dist = TrajectoryDistances<T>(gt);
  std::unordered_map<int64_t, size_t> est_of_frame;
  est_of_frame.reserve(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) est_of_frame.emplace(frames[i], i);
  const bool all_present = frames.size() == gt.size();

  std::vector<SegmentError> errors;
  errors.reserve(gt.size() / static_cast<size_t>(o.step_frames) * o.lengths_m.size() + 1);
  const auto n = static_cast<int64_t>(gt.size());
  for (int64_t first = 0; first < n; first += o.step_frames) {
    const auto first_it = est_of_frame.find(first);
    if (first_it == est_of_frame.end()) continue;
    for (const double length_d : o.lengths_m) {
      const T len = static_cast<T>(length_d);
      // lastFrameFromSegmentLength: the first frame with dist > dist[first] + len.
      int64_t last = -1;
      for (int64_t i = first; i < n; ++i) {
        if (dist[static_cast<size_t>(i)] > dist[static_cast<size_t>(first)] + len &&
            (all_present || est_of_frame.count(i) != 0)) {
          last = i;
          break;
        }
      }
      if (last == -1) continue;
      const Pose& pg_f = gt[static_cast<size_t>(first)];
      const Pose& pg_l = gt[static_cast<size_t>(last)];
      const Pose& pe_f = est[first_it->second];
      const Pose& pe_l = est[est_of_frame.at(last)];
      const Pose delta_gt = pg_f.inverse() * pg_l;
      const Pose delta_est = pe_f.inverse() * pe_l;
      const Pose error = delta_est.inverse() * delta_gt;
      const T r_err = RotationError<T>(error);
      const T t_err = TranslationError<T>(error);
      const T num_frames = static_cast<T>(last - first + 1);
      const T speed = static_cast<T>(len / (o.frame_interval_s * num_frames));
      SegmentError s;
      s.first_frame = first;
      s.last_frame = last;
      s.r_err_rad_per_m = static_cast<T>(r_err / len);
      s.t_err_m_per_m = static_cast<T>(t_err / len);
      s.length_m = len;
      s.speed_m_per_s = speed;
      errors.push_back(s);
    }
  }
  return errors;
}

// Means in precision T, as the devkit's saveStats / saveErrorPlots.
template <typename T>
KittiBin MeanOf(const std::vector<const SegmentError*>& members, double key) {
  T t = 0, r = 0;
  for (const SegmentError* s : members) {
    t += static_cast<T>(s->t_err_m_per_m);
    r += static_cast<T>(s->r_err_rad_per_m);
  }
  const T num = static_cast<T>(members.size());
  KittiBin bin;
  bin.key = key;
  bin.segments = static_cast<int>(members.size());
  bin.t_err_percent = static_cast<double>(t / num) * 100.0;
  bin.r_err_deg_per_100m = static_cast<double>(r / num) * (180.0 / kPi) * 100.0;
  return bin;
}

template <typename T>
KittiSummary Summarize(const std::vector<SegmentError>& segments, const KittiMetricOptions& o) {
  KittiSummary out;
  out.segments = static_cast<int>(segments.size());
  if (segments.empty()) return out;
  std::vector<const SegmentError*> all;
  all.reserve(segments.size());
  for (const auto& s : segments) all.push_back(&s);
  const KittiBin total = MeanOf<T>(all, 0.0);
  out.t_err_percent = total.t_err_percent;
  out.r_err_deg_per_100m = total.r_err_deg_per_100m;

  for (const double length : o.lengths_m) {
    std::vector<const SegmentError*> members;
    for (const auto& s : segments) {
      if (std::fabs(s.length_m - length) < 1.0) members.push_back(&s);
    }
    if (members.size() > 2) out.per_length.push_back(MeanOf<T>(members, length));
  }
  for (int speed = 2; speed < 25; speed += 2) {
    std::vector<const SegmentError*> members;
    for (const auto& s : segments) {
      if (std::fabs(s.speed_m_per_s - speed) < 2.0) members.push_back(&s);
    }
    if (members.size() > 2) out.per_speed.push_back(MeanOf<T>(members, speed));
  }
  return out;
}

}  // namespace

bool KittiMetricOptions::IsStandard() const {
  return lengths_m == KittiMetricOptions{}.lengths_m && step_frames == 10;
}

std::vector<SegmentError> ComputeSegmentErrors(const std::vector<Pose>& gt,
                                               const std::vector<int64_t>& frames,
                                               const std::vector<Pose>& est,
                                               const KittiMetricOptions& options) {
  DEVO_CHECK(frames.size() == est.size(), "one frame number per estimated pose");
  DEVO_CHECK(options.step_frames > 0, "step_frames must be positive");
  for (size_t i = 0; i < frames.size(); ++i) {
    DEVO_CHECK(frames[i] >= 0 && frames[i] < static_cast<int64_t>(gt.size()),
               "estimated frame outside the ground truth");
    DEVO_CHECK(i == 0 || frames[i] > frames[i - 1], "frames must be strictly increasing");
  }
  if (options.precision == Precision::kFloat) return Compute<float>(gt, frames, est, options);
  return Compute<double>(gt, frames, est, options);
}

KittiSummary SummarizeSegments(const std::vector<SegmentError>& segments,
                               const KittiMetricOptions& options) {
  if (options.precision == Precision::kFloat) return Summarize<float>(segments, options);
  return Summarize<double>(segments, options);
}

}  // namespace devo
