// The analytic photometric Jacobians against automatic differentiation of an independent
// model (the same residual written over the 9 ambient numbers of each frame block, on an
// image given in closed form, so its derivatives are exact) and against finite differences
// through the frame manifold; the manifolds themselves against numeric derivatives.
#include <gtest/gtest.h>

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "core/refine/ceres/photometric_cost.h"
#include "core/refine/ceres/pose_block.h"
#include "core/refine/keyframe_data.h"

namespace devo {
namespace {

constexpr int kW = 320, kH = 160;
const PinholeCamera kCam{300, 300, 160, 80, kW, kH};

// A smooth image in closed form (grey levels).
template <typename T>
T Image(const T& u, const T& v) {
  return T(120.0) + T(60.0) * sin(T(0.045) * u + T(0.3)) * cos(T(0.06) * v) + T(0.05) * u;
}

cv::Mat ImageWithGradients() {
  cv::Mat grey(kH, kW, CV_32F);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) grey.at<float>(y, x) = static_cast<float>(Image<double>(x, y));
  return BuildPyramid(grey, kCam, 1)[0].igg;
}

// The residual of one pattern pixel, every pixel projected on its own, over ambient frame
// blocks [t, q, log a, b].
struct Reference {
  double u, v;
  std::array<double, 8> host;
  template <typename T>
  bool operator()(const T* ph, const T* pt, const T* rho, T* r) const {
    const T* abh = ph + 7;
    const T* abt = pt + 7;
    const Eigen::Quaternion<T> qh(ph[6], ph[3], ph[4], ph[5]), qt(pt[6], pt[3], pt[4], pt[5]);
    const Eigen::Matrix<T, 3, 1> th(ph[0], ph[1], ph[2]), tt(pt[0], pt[1], pt[2]);
    for (size_t i = 0; i < 8; ++i) {
      const Eigen::Matrix<T, 3, 1> ray(T((u + kPattern[i][0] - kCam.cx) / kCam.fx),
                                       T((v + kPattern[i][1] - kCam.cy) / kCam.fy), T(1.0));
      const Eigen::Matrix<T, 3, 1> x = qt.conjugate() * (qh * (ray / rho[0]) + th - tt);
      const T pu = T(kCam.fx) * x.x() / x.z() + T(kCam.cx);
      const T pv = T(kCam.fy) * x.y() / x.z() + T(kCam.cy);
      r[i] = Image(pu, pv) - exp(abt[0] - abh[0]) * (T(host[i]) - abh[1]) - abt[1];
    }
    return true;
  }
};

struct CostSetup {
  FrameBlock host, target;  // exposures (log a, b): (0.1, 3) and (-0.05, -2)
  double rho = 1.0 / 7.0;
  double u = 140, v = 70;
  std::array<double, 8> values{};
};

CostSetup MakeSetup() {
  CostSetup s;
  Pose h = Pose::Identity(), t = Pose::Identity();
  h.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
  h.topRightCorner<3, 1>() = Eigen::Vector3d(0.3, -0.1, 2.0);
  t = h;
  Pose rel = Pose::Identity();
  rel.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.1, 1, -0.2).normalized()).toRotationMatrix();
  rel.topRightCorner<3, 1>() = Eigen::Vector3d(0.2, 0.05, 0.9);
  t = h * rel;
  s.host = ToFrameBlock(h, 0.1, 3.0);
  s.target = ToFrameBlock(t, -0.05, -2.0);
  for (size_t i = 0; i < 8; ++i) s.values[i] = 90 + 7.0 * static_cast<double>(i);
  return s;
}

TEST(PoseManifold, PlusMinusRoundTripAndTheTruePlusJacobian) {
  const CostSetup s = MakeSetup();
  PoseManifold m;
  const double delta[6] = {0.01, -0.02, 0.03, 0.004, -0.002, 0.003};
  double y[7], back[6];
  ASSERT_TRUE(m.Plus(s.host.data(), delta, y));
  ASSERT_TRUE(m.Minus(y, s.host.data(), back));
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(back[i], delta[i], 1e-12);
  // The frame manifold: the pose as above, the exposure added.
  FrameManifold fm;
  const double fdelta[8] = {0.01, -0.02, 0.03, 0.004, -0.002, 0.003, 0.05, -1.5};
  double fy[9], fback[8];
  ASSERT_TRUE(fm.Plus(s.host.data(), fdelta, fy));
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(fy[i], y[i], 1e-15);
  EXPECT_NEAR(fy[7], s.host[7] + 0.05, 1e-15);
  EXPECT_NEAR(fy[8], s.host[8] - 1.5, 1e-15);
  ASSERT_TRUE(fm.Minus(fy, s.host.data(), fback));
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(fback[i], fdelta[i], 1e-12);
  double j[42];
  TruePlusJacobian(s.host.data(), j);
  const double h = 1e-7;
  for (int k = 0; k < 6; ++k) {
    double d[6] = {0, 0, 0, 0, 0, 0}, yp[7], ym[7];
    d[k] = h;
    m.Plus(s.host.data(), d, yp);
    d[k] = -h;
    m.Plus(s.host.data(), d, ym);
    for (int r = 0; r < 7; ++r) EXPECT_NEAR(j[r * 6 + k], (yp[r] - ym[r]) / (2 * h), 1e-7);
  }
}

TEST(PhotometricCost, AnalyticJacobiansAgreeWithAutodiffAndFiniteDifferences) {
  const cv::Mat igg = ImageWithGradients();
  CostSetup s = MakeSetup();
  const PhotometricCost cost(&igg, kCam, s.u, s.v, s.values);
  TangentCost reference(
      new ceres::AutoDiffCostFunction<Reference, 8, 9, 9, 1>(new Reference{s.u, s.v, s.values}),
      {true, true, false});
  const double* params[3] = {s.host.data(), s.target.data(), &s.rho};
  const int sizes[3] = {9, 9, 1};
  double r[8], rr[8];
  std::vector<std::vector<double>> ja(3), jr(3);
  double* pa[3];
  double* pr[3];
  for (int b = 0; b < 3; ++b) {
    ja[b].assign(8 * static_cast<size_t>(sizes[b]), 0);
    jr[b].assign(8 * static_cast<size_t>(sizes[b]), 0);
    pa[b] = ja[b].data();
    pr[b] = jr[b].data();
  }
  ASSERT_TRUE(cost.Evaluate(params, r, pa));
  ASSERT_TRUE(reference.Evaluate(params, rr, pr));
  // Residuals: bilinear interpolation against the closed form (smooth image: < 0.05 grey).
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(r[i], rr[i], 0.05) << "pixel " << i;
  // Jacobians. The centre pixel (pattern index 4) has its own geometric Jacobian: equal to the
  // exact one up to the central-difference image gradient (~0.2 %); the other pixels share
  // the centre's geometric Jacobian (DSO), a few per cent off for a +-2 px pattern. Pose
  // columns (0-5) and exposure columns (7-8) are compared on their own scales; the exposure's
  // do not depend on the geometry and agree to rounding. Column 6 (the quaternion's w) is 0.
  for (int b = 0; b < 3; ++b) {
    for (int i = 0; i < 8; ++i) {
      const auto at = [&](const std::vector<double>& j, int c) { return j[i * sizes[b] + c]; };
      double scale = 0;
      for (int c = 0; c < std::min(6, sizes[b]); ++c)
        scale = std::max(scale, std::abs(at(jr[b], c)));
      const double tol = (i == 4 ? 0.005 : 0.06) * scale + 1e-9;
      for (int c = 0; c < std::min(6, sizes[b]); ++c) {
        EXPECT_NEAR(at(ja[b], c), at(jr[b], c), tol)
            << "block " << b << " pixel " << i << " column " << c;
      }
      if (sizes[b] == 9) {
        EXPECT_EQ(at(ja[b], 6), 0.0);
        for (int c = 7; c < 9; ++c) {
          EXPECT_NEAR(at(ja[b], c), at(jr[b], c), 1e-9 * (1 + std::abs(at(jr[b], c))))
              << "block " << b << " pixel " << i << " column " << c;
        }
      }
    }
  }
  // Finite differences of the analytic residual through the manifold (the target's frame
  // block, its 8 tangent directions), with pose steps that move the pixel by ~2 px, so that
  // the secant of the bilinear interpolation compares with the central-difference gradient.
  FrameManifold m;
  for (int k = 0; k < 8; ++k) {
    const double h = k < 3 ? 0.05 : k < 6 ? 0.007 : 0.01;
    double d[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    FrameBlock plus{}, minus{};
    d[k] = h;
    m.Plus(s.target.data(), d, plus.data());
    d[k] = -h;
    m.Plus(s.target.data(), d, minus.data());
    double rp[8], rm[8];
    const double* pp[3] = {s.host.data(), plus.data(), &s.rho};
    const double* pm[3] = {s.host.data(), minus.data(), &s.rho};
    cost.Evaluate(pp, rp, nullptr);
    cost.Evaluate(pm, rm, nullptr);
    const double fd = (rp[4] - rm[4]) / (2 * h);
    const int column = k < 6 ? k : k + 1;  // the tangent's column in the ambient layout
    EXPECT_NEAR(ja[1][4 * 9 + column], fd, 0.03 * std::abs(fd) + 0.3) << "tangent " << k;
  }
}

}  // namespace
}  // namespace devo
