#include "core/geometry/umeyama.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "core/common/error.h"

namespace devo {
namespace {

Eigen::Matrix3Xd RandomPoints(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 10.0);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Eigen::Vector3d(g(rng), g(rng), g(rng));
  return p;
}

TEST(Umeyama, RecoversAnExactSimilarity) {
  const Eigen::Matrix3Xd x = RandomPoints(50, 1);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -1, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(5, -7, 2);
  const double s = 0.37;
  const Eigen::Matrix3Xd y = ((s * r * x).colwise() + t).eval();
  const Sim3 a = AlignUmeyama(x, y, true);
  EXPECT_NEAR(a.scale, s, 1e-12);
  EXPECT_TRUE(a.rotation.isApprox(r, 1e-12));
  EXPECT_TRUE(a.translation.isApprox(t, 1e-10));
  const Sim3 rigid = AlignUmeyama(x, ((r * x).colwise() + t).eval(), false);
  EXPECT_EQ(rigid.scale, 1.0);
  EXPECT_TRUE(rigid.rotation.isApprox(r, 1e-12));
}

TEST(Umeyama, NeverReturnsAReflection) {
  // Mirror images: the best proper rotation, determinant +1.
  Eigen::Matrix3Xd x = RandomPoints(30, 2);
  Eigen::Matrix3Xd y = x;
  y.row(2) *= -1.0;
  const Sim3 a = AlignUmeyama(x, y, true);
  EXPECT_NEAR(a.rotation.determinant(), 1.0, 1e-12);
}

TEST(Umeyama, HandWorkedTranslationAndScale) {
  Eigen::Matrix3Xd x(3, 3), y(3, 3);
  x << 0, 1, 0, 0, 0, 1, 0, 0, 0;
  y = 2.0 * x;
  y.row(0).array() += 3.0;
  const Sim3 a = AlignUmeyama(x, y, true);
  EXPECT_NEAR(a.scale, 2.0, 1e-12);
  EXPECT_TRUE(a.rotation.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_TRUE(a.translation.isApprox(Eigen::Vector3d(3, 0, 0), 1e-12));
}

TEST(Umeyama, DegenerateSetsAreErrorsNotNaN) {
  Eigen::Matrix3Xd line(3, 10);
  for (int i = 0; i < 10; ++i) line.col(i) = Eigen::Vector3d(0, 0, i);
  EXPECT_THROW(AlignUmeyama(line, line, true), DataError);
  EXPECT_THROW(AlignUmeyama(Eigen::Matrix3Xd::Zero(3, 5), line.leftCols(5), false), DataError);
  EXPECT_THROW(AlignUmeyama(line.leftCols(2), line.leftCols(2), false), DataError);
}

TEST(ScaleOnly, IsTheLeastSquaresScale) {
  const Eigen::Matrix3Xd x = RandomPoints(20, 3);
  const Sim3 a = AlignScaleOnly(x, 2.5 * x);
  EXPECT_NEAR(a.scale, 2.5, 1e-12);
  EXPECT_TRUE(a.rotation.isIdentity());
  EXPECT_THROW(AlignScaleOnly(Eigen::Matrix3Xd::Zero(3, 4), x.leftCols(4)), DataError);
}

}  // namespace
}  // namespace devo
