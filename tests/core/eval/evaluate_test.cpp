#include "core/eval/evaluate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "tests/support/error_matchers.h"

namespace devo {
namespace {

// A car-like drive of ~1 m irregular steps (no distance ties at segment ends), curves both
// ways, a little height change.
Trajectory Drive(int n) {
  Trajectory t;
  double yaw = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    yaw += 0.02 * std::sin(i / 60.0);
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()).toRotationMatrix();
    t.world_from_cam.push_back(MakePose(r, p));
    p += r * Eigen::Vector3d(0, 0.01 * std::sin(i / 30.0), 1.0 + 0.137 * std::sin(0.37 * i));
  }
  t.source = "gt.txt";
  return t;
}

Trajectory Noisy(const Trajectory& gt, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Trajectory est;
  est.source = "est.txt";
  Pose pose = Pose::Identity();
  for (size_t i = 0; i < gt.size(); ++i) {
    if (i > 0) {
      const Pose rel = InverseRigid(gt.world_from_cam[i - 1]) * gt.world_from_cam[i];
      const Eigen::Matrix3d dr =
          Eigen::AngleAxisd(0.002 * n(rng), Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized())
              .toRotationMatrix();
      pose = pose * MakePose(rel.topLeftCorner<3, 3>() * dr,
                             1.02 * rel.topRightCorner<3, 1>() +
                                 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
    }
    est.world_from_cam.push_back(pose);
  }
  return est;
}

Trajectory Transformed(const Trajectory& t, const Sim3& s) {
  Trajectory out = t;
  for (auto& p : out.world_from_cam) {
    p = MakePose(s.rotation * p.topLeftCorner<3, 3>(),
                 s * Eigen::Vector3d(p.topRightCorner<3, 1>()));
  }
  return out;
}

Sim3 SomeSim3(double scale) {
  Sim3 s;
  s.scale = scale;
  s.rotation =
      Eigen::AngleAxisd(0.8, Eigen::Vector3d(0.2, 1, -0.3).normalized()).toRotationMatrix();
  s.translation = Eigen::Vector3d(12, -3, 40);
  return s;
}

TEST(Evaluate, ExactSim3CopyHasZeroErrorAfterSim3Alignment) {
  const Trajectory gt = Drive(900);
  const Trajectory est = Transformed(gt, SomeSim3(0.25));
  EvalOptions o;
  o.align = AlignMode::kSim3;
  const auto r = EvaluateSequence(gt, est, o, "copy");
  EXPECT_NEAR(r.alignment.scale, 4.0, 1e-9);
  EXPECT_LT(r.ate.rmse, 1e-8);
  EXPECT_LT(r.rpe_translation.rmse, 1e-8);
  EXPECT_LT(r.rpe_rotation.rmse, 1e-6);
  EXPECT_GT(r.kitti.segments, 0);
  EXPECT_LT(r.kitti.t_err_percent, 1e-4);
  EXPECT_LT(r.kitti.r_err_deg_per_100m, 1e-3);
  EXPECT_LT(r.snippet_ate.mean_m, 1e-8);
  // Without alignment the same copy is far off.
  o.align = AlignMode::kNone;
  EXPECT_GT(EvaluateSequence(gt, est, o, "copy").ate.rmse, 10.0);
}

TEST(Evaluate, Se3AlignmentLeavesTheKittiMetricUnchanged) {
  const Trajectory gt = Drive(1200);
  const Trajectory est = Noisy(gt, 5);
  const Trajectory moved = Transformed(est, SomeSim3(1.0));
  for (const Precision p : {Precision::kDouble, Precision::kFloat}) {
    EvalOptions none;
    none.kitti.precision = p;
    EvalOptions se3 = none;
    se3.align = AlignMode::kSe3;
    const auto a = EvaluateSequence(gt, est, none, "a");
    const auto b = EvaluateSequence(gt, moved, se3, "b");
    const double tol = p == Precision::kDouble ? 1e-9 : 1e-5;
    ASSERT_EQ(a.kitti.segments, b.kitti.segments);
    EXPECT_NEAR(b.kitti.t_err_percent / a.kitti.t_err_percent, 1.0, tol);
    EXPECT_NEAR(b.kitti.r_err_deg_per_100m / a.kitti.r_err_deg_per_100m, 1.0, tol);
    EXPECT_GT(a.kitti.t_err_percent, 1.0);  // the 2 % scale drift is visible
    // Alignment does change the ATE, which is why it is stated with every number.
    EXPECT_LT(b.ate.rmse, EvaluateSequence(gt, moved, none, "c").ate.rmse);
  }
}

TEST(Evaluate, FloatAndDoubleAgreeToTheDevkitTolerance) {
  const Trajectory gt = Drive(1200);
  const Trajectory est = Noisy(gt, 9);
  EvalOptions f, d;
  d.kitti.precision = Precision::kDouble;
  const auto a = EvaluateSequence(gt, est, f, "f");
  const auto b = EvaluateSequence(gt, est, d, "d");
  EXPECT_NEAR(a.kitti.t_err_percent / b.kitti.t_err_percent, 1.0, 1e-4);
  EXPECT_NEAR(a.kitti.r_err_deg_per_100m / b.kitti.r_err_deg_per_100m, 1.0, 1e-4);
}

TEST(Evaluate, PooledFigureIsWeightedBySegmentCount) {
  const Trajectory long_gt = Drive(1200);
  Trajectory short_gt = Drive(300);
  const auto a = EvaluateSequence(long_gt, Noisy(long_gt, 1), {}, "long");
  const auto b = EvaluateSequence(short_gt, Noisy(short_gt, 2), {}, "short");
  ASSERT_NE(a.kitti.segments, b.kitti.segments);
  const KittiSummary pooled = PoolKitti({a, b}, {});
  EXPECT_EQ(pooled.segments, a.kitti.segments + b.kitti.segments);
  const double weighted =
      (a.kitti.t_err_percent * a.kitti.segments + b.kitti.t_err_percent * b.kitti.segments) /
      (a.kitti.segments + b.kitti.segments);
  EXPECT_NEAR(pooled.t_err_percent, weighted, 1e-4);
}

TEST(Evaluate, ShortSequenceSaysSoAndShortSegmentsAreLabelled) {
  const Trajectory gt = Drive(60);
  const auto r = EvaluateSequence(gt, Noisy(gt, 3), {}, "short");
  EXPECT_EQ(r.kitti.segments, 0);
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes.back().find("shorter than the shortest segment (100 m)"), std::string::npos);
  EvalOptions o;
  o.kitti.lengths_m = {10, 20, 30, 40, 50};
  const auto s = EvaluateSequence(gt, Noisy(gt, 3), o, "short");
  EXPECT_GT(s.kitti.segments, 0);
  EXPECT_NE(s.notes.front().find("non-standard"), std::string::npos);
}

TEST(Evaluate, LengthMismatchAndDegenerateAlignmentNameTheEstimate) {
  const Trajectory gt = Drive(50);
  Trajectory est = gt;
  est.source = "est.txt";
  est.world_from_cam.pop_back();
  EXPECT_INPUT_ERROR(EvaluateSequence(gt, est, {}, "x"), IoError, 0,
                     "est.txt: 49 poses, but the ground truth gt.txt has 50");
  Trajectory line;
  line.source = "line.txt";
  for (int i = 0; i < 50; ++i)
    line.world_from_cam.push_back(MakePose(Eigen::Matrix3d::Identity(), {0, 0, double(i)}));
  EvalOptions o;
  o.align = AlignMode::kSe3;
  EXPECT_INPUT_ERROR(EvaluateSequence(line, line, o, "x"), IoError, 0, "degenerate alignment");
}

TEST(Evaluate, IndexedEstimateIsMatchedByFrame) {
  const Trajectory gt = Drive(400);
  const Trajectory full = Noisy(gt, 4);
  Trajectory est;
  est.source = "idx.txt";
  for (size_t i = 0; i < gt.size(); i += 3) {
    est.world_from_cam.push_back(full.world_from_cam[i]);
    est.frame_indices.push_back(static_cast<int64_t>(i));
  }
  EvalOptions o;
  o.rpe_delta_frames = 3;
  const auto r = EvaluateSequence(gt, est, o, "idx");
  EXPECT_EQ(r.match, MatchMethod::kIndex);
  EXPECT_EQ(r.frames, est.size());
  EXPECT_EQ(r.rpe_translation.count, est.size() - 1);
  const auto ref = EvaluateSequence(gt, full, o, "full");
  EXPECT_NEAR(r.ate.rmse, ref.ate.rmse, 0.2 * ref.ate.rmse);
  est.frame_indices.back() = 400;
  EXPECT_INPUT_ERROR(EvaluateSequence(gt, est, o, "idx"), IoError, 0, "beyond the ground truth");
}

TEST(Evaluate, TumFilesAreMatchedByTimestamp) {
  Trajectory gt = Drive(100);
  for (size_t i = 0; i < gt.size(); ++i) gt.timestamps_s.push_back(100.0 + 0.1 * i);
  Trajectory est;
  est.source = "tum.txt";
  for (size_t i = 10; i < 60; i += 2) {  // a subset, stamped 3 ms late
    est.world_from_cam.push_back(gt.world_from_cam[i]);
    est.timestamps_s.push_back(gt.timestamps_s[i] + 0.003);
  }
  est.world_from_cam.push_back(gt.world_from_cam[70]);
  est.timestamps_s.push_back(gt.timestamps_s[70] + 0.05);  // too far from any pose
  EvalOptions o;
  o.align = AlignMode::kSe3;
  const auto r = EvaluateSequence(gt, est, o, "tum");
  EXPECT_EQ(r.match, MatchMethod::kTimestamp);
  EXPECT_EQ(r.frames, 25u);
  EXPECT_LT(r.ate.rmse, 1e-9);
}

}  // namespace
}  // namespace devo
