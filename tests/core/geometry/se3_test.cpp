#include "core/geometry/se3.h"

#include <gtest/gtest.h>

#include <random>

namespace devo {
namespace {

TEST(Se3, RotationAngleMatchesAngleAxisOverTheWholeRange) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double angle : {0.0, 1e-8, 1e-4, 0.01, 0.5, 1.5, 3.0, 3.14159}) {
    const Eigen::Vector3d axis = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    EXPECT_NEAR(RotationAngleRad(r), angle, 1e-12 + 1e-9 * angle) << angle;
  }
}

TEST(Se3, SmallAngleSurvivesRoundedRotationBlocks) {
  // A 0.01 deg rotation written with 9 decimals: the acos form errs by ~1e-2 deg here.
  const double angle = 0.01 * M_PI / 180.0;
  Eigen::Matrix3d r = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()).toRotationMatrix();
  r = (r * 1e9).array().round() / 1e9;
  r(0, 0) -= 6e-8;  // as a %.9f writer can leave it
  EXPECT_NEAR(RotationAngleRad(r), angle, 1e-7);
}

TEST(Se3, InverseRigidIsTheInverse) {
  const Pose t =
      MakePose(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix(),
               Eigen::Vector3d(4, -5, 6));
  EXPECT_TRUE((InverseRigid(t) * t).isApprox(Pose::Identity(), 1e-12));
  EXPECT_TRUE(InverseRigid(t).isApprox(t.inverse(), 1e-12));
}

TEST(Se3, OrthonormalityErrorAndNearestRotation) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_LT(OrthonormalityError(r), 1e-15);
  Eigen::Matrix3d m = r;
  m(0, 1) += 1e-3;
  EXPECT_GT(OrthonormalityError(m), 5e-4);
  const Eigen::Matrix3d fixed = NearestRotation(m);
  EXPECT_LT(OrthonormalityError(fixed), 1e-12);
  EXPECT_NEAR(fixed.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(fixed.isApprox(r, 1e-3));
}

TEST(MotionShare, EndsAreIdentityAndTheMotionAndHalvesCompose) {
  const Pose m =
      MakePose(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix(),
               Eigen::Vector3d(0.5, -0.2, 2.0));
  EXPECT_TRUE(MotionShare(m, 0.0).isApprox(Pose::Identity(), 1e-12));
  EXPECT_TRUE(MotionShare(m, 1.0).isApprox(m, 1e-12));
  const Pose half = MotionShare(m, 0.5);
  EXPECT_NEAR(RotationAngleRad(half.topLeftCorner<3, 3>()), 0.15, 1e-12);
  EXPECT_TRUE((half.topRightCorner<3, 1>().isApprox(Eigen::Vector3d(0.25, -0.1, 1.0), 1e-12)));
  // A pure translation or a pure rotation: two halves make the whole exactly.
  const Pose t = MakePose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(1, 2, 3));
  EXPECT_TRUE((MotionShare(t, 0.5) * MotionShare(t, 0.5)).isApprox(t, 1e-12));
  const Pose r = MakePose(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()).toRotationMatrix(),
                          Eigen::Vector3d::Zero());
  EXPECT_TRUE((MotionShare(r, 0.25) * MotionShare(r, 0.75)).isApprox(r, 1e-12));
}

}  // namespace
}  // namespace devo
