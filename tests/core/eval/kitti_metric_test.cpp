#include "core/eval/kitti_metric.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numeric>

namespace devo {
namespace {

std::vector<Pose> StraightLine(int n, double step_m) {
  std::vector<Pose> poses;
  poses.reserve(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i)
    poses.push_back(MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, step_m * i)));
  return poses;
}

std::vector<int64_t> AllFrames(size_t n) {
  std::vector<int64_t> f(n);
  std::iota(f.begin(), f.end(), 0);
  return f;
}

TEST(KittiMetric, StraightLineWithOnePercentLongerStepsHandWorked) {
  // 1000 frames, 1 m apart; the estimate steps 1.01 m. A segment of length L ends at the
  // first frame more than L m away, L + 1 frames on: |t(E)| = 1.01 (L + 1) - (L + 1), so
  // t_err = 0.01 (L + 1) / L, and no rotation error.
  const auto gt = StraightLine(1000, 1.0);
  const auto est = StraightLine(1000, 1.01);
  for (const Precision p : {Precision::kFloat, Precision::kDouble}) {
    KittiMetricOptions o;
    o.precision = p;
    const auto segments = ComputeSegmentErrors(gt, AllFrames(1000), est, o);
    // Starts f = 0, 10, ... with f + L + 1 <= 999: 90 + 80 + ... + 20 = 440 segments.
    ASSERT_EQ(segments.size(), 440u);
    double expected_sum = 0.0;
    for (const auto& s : segments) {
      EXPECT_EQ(s.last_frame - s.first_frame, static_cast<int64_t>(s.length_m) + 1);
      EXPECT_NEAR(s.t_err_m_per_m, 0.01 * (s.length_m + 1) / s.length_m, 1e-6);
      EXPECT_EQ(s.r_err_rad_per_m, 0.0);
      EXPECT_NEAR(s.speed_m_per_s, s.length_m / (0.1 * (s.length_m + 2)), 1e-4);
      expected_sum += 0.01 * (s.length_m + 1) / s.length_m;
    }
    const KittiSummary summary = SummarizeSegments(segments, o);
    EXPECT_EQ(summary.segments, 440);
    EXPECT_NEAR(summary.t_err_percent, 100.0 * expected_sum / 440.0, 1e-4);
    EXPECT_EQ(summary.r_err_deg_per_100m, 0.0);
    ASSERT_EQ(summary.per_length.size(), 8u);
    EXPECT_EQ(summary.per_length[0].segments, 90);
    EXPECT_NEAR(summary.per_length[0].t_err_percent, 1.01, 1e-4);
    EXPECT_NEAR(summary.per_length[7].t_err_percent, 100 * 0.01 * 801.0 / 800.0, 1e-4);
  }
}

TEST(KittiMetric, FourPoseSquareHandWorked) {
  // Corners of a 100 m square; only frame 0 starts a segment. 100 m: last = frame 2
  // (200 m > 100 m), 200 m: last = frame 3; 300 m: no frame beyond.
  std::vector<Pose> gt = {MakePose(Eigen::Matrix3d::Identity(), {0, 0, 0}),
                          MakePose(Eigen::Matrix3d::Identity(), {100, 0, 0}),
                          MakePose(Eigen::Matrix3d::Identity(), {100, 0, 100}),
                          MakePose(Eigen::Matrix3d::Identity(), {0, 0, 100})};
  std::vector<Pose> est = gt;
  // The estimate's last corner is 10 m too far and yawed by 2 degrees:
  // E = inv(est_rel) gt_rel has |t| = |R^T (0, 0, -10)| = 10 and angle 2 deg.
  est[3] =
      MakePose(Eigen::AngleAxisd(2.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix(),
               {0, 0, 110});
  const auto segments = ComputeSegmentErrors(gt, AllFrames(4), est, {});
  ASSERT_EQ(segments.size(), 2u);
  EXPECT_EQ(segments[0].last_frame, 2);
  EXPECT_EQ(segments[1].last_frame, 3);
  EXPECT_NEAR(segments[0].t_err_m_per_m, 0.0, 1e-9);
  EXPECT_NEAR(segments[1].t_err_m_per_m, 10.0 / 200.0, 1e-7);
  EXPECT_NEAR(segments[1].r_err_rad_per_m, (2.0 * M_PI / 180.0) / 200.0, 1e-7);
  const KittiSummary s = SummarizeSegments(segments, {});
  EXPECT_NEAR(s.t_err_percent, 2.5, 1e-5);
  EXPECT_NEAR(s.r_err_deg_per_100m, 0.5, 1e-4);
  EXPECT_TRUE(s.per_length.empty());  // fewer than 3 segments per bin
}

TEST(KittiMetric, ShorterThanTheShortestSegmentHasNoSegment) {
  const auto gt = StraightLine(60, 1.0);
  EXPECT_TRUE(ComputeSegmentErrors(gt, AllFrames(60), gt, {}).empty());
  KittiMetricOptions shorter;
  shorter.lengths_m = {10, 20, 30};
  EXPECT_FALSE(shorter.IsStandard());
  EXPECT_TRUE(KittiMetricOptions{}.IsStandard());
  EXPECT_EQ(ComputeSegmentErrors(gt, AllFrames(60), gt, shorter).size(), 5u + 4u + 3u);
}

TEST(KittiMetric, MissingFramesUseTheNextPresentFrame) {
  const auto gt = StraightLine(400, 1.0);
  const auto est_full = StraightLine(400, 1.01);
  std::vector<int64_t> frames;
  std::vector<Pose> est;
  for (int64_t f = 0; f < 400; f += 2) {  // every other frame
    frames.push_back(f);
    est.push_back(est_full[static_cast<size_t>(f)]);
  }
  const auto segments = ComputeSegmentErrors(gt, frames, est, {});
  ASSERT_FALSE(segments.empty());
  for (const auto& s : segments) {
    EXPECT_EQ(s.last_frame % 2, 0);
    EXPECT_EQ(s.first_frame % 10, 0);
    EXPECT_NEAR(s.t_err_m_per_m,
                0.01 * static_cast<double>(s.last_frame - s.first_frame) / s.length_m, 1e-6);
  }
}

}  // namespace
}  // namespace devo
