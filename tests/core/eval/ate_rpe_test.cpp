#include "core/eval/ate_rpe.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numeric>

namespace devo {
namespace {

TEST(ErrorStats, HandWorked) {
  const ErrorStats s = ComputeStats({3.0, 4.0, 0.0, 5.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 3.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(50.0 / 4.0));
  EXPECT_DOUBLE_EQ(s.median, 3.5);
  EXPECT_DOUBLE_EQ(s.min, 0.0);
  EXPECT_DOUBLE_EQ(s.max, 5.0);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt((0.0 + 1.0 + 9.0 + 4.0) / 4.0));
  EXPECT_EQ(ComputeStats({}).count, 0u);
}

std::vector<Pose> Circle(int n) {
  std::vector<Pose> poses;
  for (int i = 0; i < n; ++i) {
    const double a = 0.05 * i;
    poses.push_back(MakePose(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                             Eigen::Vector3d(20 * std::sin(a), 0.1 * i, 20 * std::cos(a))));
  }
  return poses;
}

std::vector<int64_t> Frames(size_t n) {
  std::vector<int64_t> f(n);
  std::iota(f.begin(), f.end(), 0);
  return f;
}

TEST(Rpe, OnePerturbedStepShowsUpInTwoPairs) {
  const auto gt = Circle(20);
  auto est = gt;
  // Frame 10 is shifted by 0.3 m along x of the world and rotated 1 deg about its own z.
  est[10] =
      MakePose(gt[10].topLeftCorner<3, 3>() *
                   Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
               gt[10].topRightCorner<3, 1>() + Eigen::Vector3d(0.3, 0, 0));
  const RpeErrors rpe = RelativePoseErrors(gt, est, Frames(20), 1);
  ASSERT_EQ(rpe.translation_m.size(), 19u);
  for (size_t i = 0; i < 19; ++i) {
    if (i == 9 || i == 10) {
      EXPECT_NEAR(rpe.rotation_deg[i], 1.0, 1e-9);
      EXPECT_GT(rpe.translation_m[i], 0.1);
    } else {
      EXPECT_NEAR(rpe.translation_m[i], 0.0, 1e-9);
      EXPECT_NEAR(rpe.rotation_deg[i], 0.0, 1e-9);
    }
  }
  // Pair (9, 10): E = inv(Q9^-1 Q10) P9^-1 P10 has translation R10^T * 0.3 e_x: norm 0.3.
  EXPECT_NEAR(rpe.translation_m[9], 0.3, 1e-9);
  EXPECT_EQ(RelativePoseErrors(gt, est, Frames(20), 5).translation_m.size(), 15u);
}

TEST(Ate, IsThePositionDifference) {
  const auto gt = Circle(5);
  auto est = gt;
  est[2](1, 3) += 2.0;
  const auto e = AbsoluteTranslationErrors(gt, est);
  EXPECT_EQ(e, (std::vector<double>{0, 0, 2.0, 0, 0}));
}

TEST(SnippetAte, IsScaleFreeAndHandWorked) {
  const auto gt = Circle(12);
  std::vector<Pose> scaled = gt;
  for (auto& p : scaled) p.topRightCorner<3, 1>() *= 3.0;  // any global scale is forgiven
  const SnippetAte zero = ComputeSnippetAte(gt, scaled, Frames(12), 5);
  EXPECT_EQ(zero.snippets, 8u);
  EXPECT_NEAR(zero.mean_m, 0.0, 1e-12);

  // Straight snippet: gt at 0..4 m, estimate at 0, 1, 2, 3, 5 along z (identity rotations).
  std::vector<Pose> g, p;
  for (int i = 0; i < 5; ++i) {
    g.push_back(MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, i)));
    p.push_back(MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, i == 4 ? 5 : i)));
  }
  // s = (0+1+4+9+20) / (0+1+4+9+25) = 34/39; error = sqrt(sum (s p - g)^2) / 5.
  const double s = 34.0 / 39.0;
  double sq = 0.0;
  for (int i = 0; i < 5; ++i) sq += std::pow(s * (i == 4 ? 5 : i) - i, 2);
  const SnippetAte one = ComputeSnippetAte(g, p, Frames(5), 5);
  EXPECT_EQ(one.snippets, 1u);
  EXPECT_NEAR(one.mean_m, std::sqrt(sq) / 5.0, 1e-12);
  EXPECT_EQ(one.std_m, 0.0);
}

}  // namespace
}  // namespace devo
