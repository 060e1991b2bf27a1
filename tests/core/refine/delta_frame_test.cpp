// Frame blocks as increments (delta_frame.h): the right Jacobian of SO(3) and the Jacobians
// with respect to the increment against central differences of the residual at a nonzero
// increment (where the right Jacobian differs from the identity), the cached and the
// computed-on-the-spot states against each other, and the photometric cost of the hot path
// against the generic wrapper, the skipped last Jacobian evaluation against a full solve, the
// pair cache and the tracker's residual over the target alone against the full residual.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "core/refine/ceres/delta_frame.h"
#include "core/refine/keyframe_data.h"

namespace devo {
namespace {

constexpr int kW = 320, kH = 160;
const PinholeCamera kCam{300, 300, 160, 80, kW, kH};

cv::Mat SmoothImage() {
  cv::Mat grey(kH, kW, CV_32F);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      grey.at<float>(y, x) =
          static_cast<float>(120 + 60 * std::sin(0.045 * x + 0.3) * std::cos(0.06 * y) + 0.05 * x);
    }
  }
  return BuildPyramid(grey, kCam, 1)[0].igg;
}

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d ExpSO3(const Eigen::Vector3d& w) { return QuatExp(w).toRotationMatrix(); }

TEST(DeltaFrame, RightJacobianMatchesFiniteDifferences) {
  for (const Eigen::Vector3d& w : {Eigen::Vector3d(0.3, -0.2, 0.5), Eigen::Vector3d(1e-6, 0, 2e-6),
                                   Eigen::Vector3d(0, 0, 0)}) {
    const Eigen::Matrix3d jr = RightJacobianSO3(w);
    const double h = 1e-6;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k) * h;
      // Exp(w)^-1 Exp(w + e) = Exp(Jr e) to first order.
      const Eigen::Vector3d plus = LogSO3(ExpSO3(w).transpose() * ExpSO3(w + e));
      const Eigen::Vector3d minus = LogSO3(ExpSO3(w).transpose() * ExpSO3(w - e));
      const Eigen::Vector3d fd = (plus - minus) / (2 * h);
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(jr(r, k), fd[r], 1e-7) << "w " << w.transpose();
    }
  }
  // Far from the identity the right Jacobian is not the identity (the case the wrapper exists
  // for): at |w| = 0.62 it is off by ~0.3 in its skew part.
  EXPECT_GT((RightJacobianSO3(Eigen::Vector3d(0.3, -0.2, 0.5)) - Eigen::Matrix3d::Identity())
                .cwiseAbs()
                .maxCoeff(),
            0.1);
}

struct TwoFrames {
  cv::Mat igg = SmoothImage();
  std::vector<DeltaFrame> frames;
  double rho = 1.0 / 7.0;
  std::array<double, 8> values{};
  TwoFrames() {
    Pose h = Pose::Identity();
    h.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(0.1, Eigen::Vector3d(0.2, 1, 0.1).normalized()).toRotationMatrix();
    h.topRightCorner<3, 1>() = Eigen::Vector3d(0.3, -0.1, 2.0);
    Pose rel = Pose::Identity();
    rel.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(0.03, Eigen::Vector3d(0.1, 1, -0.2).normalized()).toRotationMatrix();
    rel.topRightCorner<3, 1>() = Eigen::Vector3d(0.2, 0.05, 0.9);
    frames.emplace_back(ToFrameBlock(h, 0.1, 3.0));
    frames.emplace_back(ToFrameBlock(h * rel, -0.05, -2.0));
    // Nonzero increments: the rotation's large enough that Jr matters, small enough that the
    // point stays inside the image.
    frames[0].delta = {0.02, -0.01, 0.03, 0.04, -0.03, 0.02, 0.05, 1.0};
    frames[1].delta = {-0.03, 0.02, 0.01, -0.035, 0.045, -0.02, -0.04, -0.5};
    for (auto& f : frames) f.Update();
    for (size_t i = 0; i < 8; ++i) values[i] = 90 + 7.0 * static_cast<double>(i);
  }
};

TEST(DeltaFrame, PhotometricJacobiansAreThoseOfTheIncrement) {
  TwoFrames s;
  const DeltaPhotometricCost cost(&s.igg, kCam, 140, 70, s.values, &s.frames[0], &s.frames[1]);
  const double* params[3] = {s.frames[0].delta.data(), s.frames[1].delta.data(), &s.rho};
  double r[8], j0[64], j1[64], jr[8];
  double* jac[3] = {j0, j1, jr};
  ASSERT_TRUE(cost.Evaluate(params, r, jac));
  ASSERT_FALSE(std::all_of(r, r + 8, [](double v) { return v == 0; })) << "the point is not seen";
  // Central differences over each increment coordinate of the target, at the centre pixel
  // (index 4: its geometric Jacobian is its own), with steps that move it by ~1-2 px so the
  // secant of the bilinear interpolation compares with the image gradient. The increments
  // passed differ from the frames' cached ones: the states are computed on the spot.
  for (int b = 0; b < 2; ++b) {
    for (int k = 0; k < 8; ++k) {
      const double h = k < 3 ? 0.05 : k < 6 ? 0.007 : 0.01;
      FrameDelta plus = s.frames[static_cast<size_t>(b)].delta, minus = plus;
      plus[static_cast<size_t>(k)] += h;
      minus[static_cast<size_t>(k)] -= h;
      const double* pp[3] = {params[0], params[1], &s.rho};
      const double* pm[3] = {params[0], params[1], &s.rho};
      pp[b] = plus.data();
      pm[b] = minus.data();
      double rp[8], rm[8];
      ASSERT_TRUE(cost.Evaluate(pp, rp, nullptr));
      ASSERT_TRUE(cost.Evaluate(pm, rm, nullptr));
      const double fd = (rp[4] - rm[4]) / (2 * h);
      const double analytic = (b == 0 ? j0 : j1)[4 * 8 + k];
      EXPECT_NEAR(analytic, fd, 0.03 * std::abs(fd) + 0.3) << "frame " << b << " coordinate " << k;
    }
  }
}

TEST(DeltaFrame, CachedAndComputedStatesAgreeAndTheWrapperMatchesTheHotPath) {
  TwoFrames s;
  const DeltaPhotometricCost hot(&s.igg, kCam, 140, 70, s.values, &s.frames[0], &s.frames[1]);
  const DeltaCost wrapped(new PhotometricCost(&s.igg, kCam, 140, 70, s.values),
                          {&s.frames[0], &s.frames[1], nullptr});
  ASSERT_EQ(wrapped.parameter_block_sizes(), hot.parameter_block_sizes());
  // The cache's increments, and copies of them at other addresses with the cache made stale
  // (the states computed from x0 on the spot): all give the same numbers.
  FrameDelta c0 = s.frames[0].delta, c1 = s.frames[1].delta;
  const double* cached[3] = {s.frames[0].delta.data(), s.frames[1].delta.data(), &s.rho};
  double out[4][8 + 64 + 64 + 8];
  auto eval = [&](const ceres::CostFunction& c, const double* const* p, double* o) {
    double* jac[3] = {o + 8, o + 72, o + 136};
    ASSERT_TRUE(c.Evaluate(p, o, jac));
  };
  eval(hot, cached, out[0]);
  eval(wrapped, cached, out[1]);
  for (auto& f : s.frames) f.at[0] += 1.0;  // stale: every evaluation recomputes
  const double* copies[3] = {c0.data(), c1.data(), &s.rho};
  eval(hot, copies, out[2]);
  eval(wrapped, copies, out[3]);
  for (int v = 1; v < 4; ++v) {
    for (int i = 0; i < 144; ++i) EXPECT_EQ(out[v][i], out[0][i]) << "variant " << v << " " << i;
  }
  // And the residual is the one of the ambient cost at x0 [+] delta.
  FrameBlock x0, x1;
  FrameManifold().Plus(s.frames[0].x0.data(), c0.data(), x0.data());
  FrameManifold().Plus(s.frames[1].x0.data(), c1.data(), x1.data());
  const PhotometricCost ambient(&s.igg, kCam, 140, 70, s.values);
  const double* pa[3] = {x0.data(), x1.data(), &s.rho};
  double ra[8];
  ASSERT_TRUE(ambient.Evaluate(pa, ra, nullptr));
  for (int i = 0; i < 8; ++i) EXPECT_EQ(out[0][i], ra[i]);
}

TEST(DeltaFrame, TheJacobianAtTheLastResidualsPointReusesTheirSamples) {
  TwoFrames s;
  cv::Mat image = s.igg.clone();
  const DeltaPhotometricCost cost(&image, kCam, 140, 70, s.values, &s.frames[0], &s.frames[1]);
  const PhotometricCost reference(&s.igg, kCam, 140, 70, s.values);
  FrameDelta d1 = s.frames[1].delta;
  const double* params[3] = {s.frames[0].delta.data(), d1.data(), &s.rho};
  FrameBlock x1;
  auto expected = [&](double* r, double* j1) {  // the ambient cost on the unchanged image
    FrameManifold().Plus(s.frames[1].x0.data(), d1.data(), x1.data());
    const double* pa[3] = {s.frames[0].x.data(), x1.data(), &s.rho};
    double j0[72], jt[72], jr[8];
    double* jac[3] = {j0, jt, jr};
    ASSERT_TRUE(reference.Evaluate(pa, r, jac));
    const Eigen::Matrix3d m = RightJacobianSO3(Eigen::Vector3d(d1[3], d1[4], d1[5]));
    for (int i = 0; i < 8; ++i) {
      for (int c = 0; c < 3; ++c) j1[i * 8 + c] = jt[i * 9 + c];
      for (int c = 0; c < 3; ++c) {
        j1[i * 8 + 3 + c] =
            jt[i * 9 + 3] * m(0, c) + jt[i * 9 + 4] * m(1, c) + jt[i * 9 + 5] * m(2, c);
      }
      j1[i * 8 + 6] = jt[i * 9 + 7];
      j1[i * 8 + 7] = jt[i * 9 + 8];
    }
  };
  double r[8], j0[64], j1[64], jr[8];
  double* jac[3] = {j0, j1, jr};
  ASSERT_TRUE(cost.Evaluate(params, r, nullptr));  // the residuals: sampled here
  // The image changes under the cost: an evaluation at the same point must not look at it
  // (the samples are reused), one at another point must.
  image.setTo(cv::Scalar::all(0));
  ASSERT_TRUE(cost.Evaluate(params, r, jac));
  double er[8], ej1[64];
  expected(er, ej1);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(r[i], er[i]) << "residual " << i;
  for (int i = 0; i < 64; ++i) EXPECT_EQ(j1[i], ej1[i]) << "target Jacobian " << i;
  d1[0] += 0.01;  // another point: sampled again, from the (now black) image
  ASSERT_TRUE(cost.Evaluate(params, r, jac));
  // On a black image r_i = 0 - exp(la_t - la_h) (I_h,i - b_h) - b_t.
  FrameManifold().Plus(s.frames[1].x0.data(), d1.data(), x1.data());
  const FrameBlock& xh = s.frames[0].x;
  for (size_t i = 0; i < 8; ++i) {
    EXPECT_NEAR(r[i], -std::exp(x1[7] - xh[7]) * (s.values[i] - xh[8]) - x1[8], 1e-9)
        << "residual " << i << " came from stale samples";
  }
}

// A pair's motion computed once per evaluation point (RelativeCache) gives the numbers computed
// per residual, at the cached point, after the frames move (the cache must see the new
// generation), and away from the cache (states computed on the spot).
TEST(DeltaFrame, ThePairCacheGivesTheNumbersOfEveryResidualsOwnComputation) {
  TwoFrames s;
  const RelativeCache pair(&s.frames[0], &s.frames[1]);
  const DeltaPhotometricCost own(&s.igg, kCam, 140, 70, s.values, &s.frames[0], &s.frames[1]);
  const DeltaPhotometricCost shared(&s.igg, kCam, 140, 70, s.values, &s.frames[0], &s.frames[1],
                                    &pair);
  auto eval = [&](const ceres::CostFunction& c, const double* const* p, double* o) {
    double* jac[3] = {o + 8, o + 72, o + 136};
    ASSERT_TRUE(c.Evaluate(p, o, jac));
  };
  auto expect_same = [](const double* a, const double* b, const char* what) {
    for (int i = 0; i < 144; ++i) EXPECT_EQ(a[i], b[i]) << what << " " << i;
  };
  double a[144], b[144];
  const double* cached[3] = {s.frames[0].delta.data(), s.frames[1].delta.data(), &s.rho};
  eval(own, cached, a);
  eval(shared, cached, b);
  expect_same(a, b, "at the cached point");
  // The solver moves the target: its state is updated, the cache's value is stale.
  s.frames[1].delta[2] += 0.05;
  s.frames[1].delta[4] -= 0.01;
  s.frames[1].Update();
  eval(own, cached, a);
  eval(shared, cached, b);
  expect_same(a, b, "after the target moved");
  double moved[8];
  own.Evaluate(cached, moved, nullptr);
  double before[144];
  FrameDelta back = s.frames[1].delta;
  back[2] -= 0.05;
  back[4] += 0.01;
  const double* other[3] = {s.frames[0].delta.data(), back.data(), &s.rho};
  eval(shared, other, before);  // away from the cache: on the spot
  EXPECT_NE(before[4], moved[4]) << "the move must change the residual for this test to bite";
  eval(own, other, a);
  expect_same(a, before, "away from the cache");
}

// The tracker's residual over the target's increment alone is the full residual with the host
// at a zero increment and the inverse depth held: the same residuals and target Jacobian.
TEST(DeltaFrame, TheTrackersResidualIsTheFullOneWithTheHostAndDepthHeld) {
  TwoFrames s;
  s.frames[0].delta = {};
  s.frames[0].Update();
  const RelativeCache pair(&s.frames[0], &s.frames[1]);
  const DeltaPhotometricCost full(&s.igg, kCam, 140, 70, s.values, &s.frames[0], &s.frames[1]);
  const DeltaTargetPhotometricCost target(&s.igg, kCam, 140, 70, s.values, &s.frames[0],
                                          &s.frames[1], s.rho, &pair);
  ASSERT_EQ(target.parameter_block_sizes(), std::vector<int32_t>{kFrameTangent});
  const double* params[3] = {s.frames[0].delta.data(), s.frames[1].delta.data(), &s.rho};
  double r[8], j0[64], j1[64], jr[8];
  double* jac[3] = {j0, j1, jr};
  ASSERT_TRUE(full.Evaluate(params, r, jac));
  const double* tp[1] = {s.frames[1].delta.data()};
  double rt[8], jt[64];
  double* tjac[1] = {jt};
  ASSERT_TRUE(target.Evaluate(tp, rt, tjac));
  for (int i = 0; i < 8; ++i) EXPECT_EQ(rt[i], r[i]) << "residual " << i;
  for (int i = 0; i < 64; ++i) EXPECT_EQ(jt[i], j1[i]) << "Jacobian " << i;
  ASSERT_FALSE(std::all_of(r, r + 8, [](double v) { return v == 0; })) << "the point is not seen";
}

// Residuals at a given relative motion (the tracker's cost over many points at one pose) are
// Evaluate's, and a point that is not seen gives false and zeros.
TEST(DeltaFrame, ResidualsAtAPairsRelativeMotionAreEvaluates) {
  TwoFrames s;
  const PhotometricCost cost(&s.igg, kCam, 140, 70, s.values);
  const double* pa[3] = {s.frames[0].x.data(), s.frames[1].x.data(), &s.rho};
  double r[8], rr[8];
  ASSERT_TRUE(cost.Evaluate(pa, r, nullptr));
  const auto rel = PhotometricCost::RelativeOf(s.frames[0].x.data(), s.frames[1].x.data());
  ASSERT_TRUE(cost.Residuals(rel, s.rho, rr));
  for (int i = 0; i < 8; ++i) EXPECT_EQ(rr[i], r[i]) << i;
  ASSERT_FALSE(std::all_of(r, r + 8, [](double v) { return v == 0; }));
  // Behind the camera (a negative inverse depth): not seen.
  std::fill(rr, rr + 8, 1.0);
  EXPECT_FALSE(cost.Residuals(rel, -s.rho, rr));
  for (double v : rr) EXPECT_EQ(v, 0.0);
  // Far outside the target image: not seen either.
  const PhotometricCost outside(&s.igg, kCam, 140 + 4 * kW, 70, s.values);
  EXPECT_FALSE(outside.Residuals(rel, s.rho, rr));
}

// The last iteration's Jacobian goes unused (DeltaCallback as an iteration callback): a solve
// that skips it gives the same solution bit for bit as one that computes it, and the skip
// happens exactly once where the last step is accepted. A skip one iteration early would
// hand the last step zero Jacobians (no step at all), so the two solutions would differ.
TEST(DeltaFrame, SkippingTheLastJacobianChangesNothing) {
  const cv::Mat igg = SmoothImage();
  const FrameBlock host = ToFrameBlock(Pose::Identity(), 0, 0);
  Pose off = Pose::Identity();
  off.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.01, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  off.topRightCorner<3, 1>() = Eigen::Vector3d(0.04, -0.03, 0.05);
  struct Point {
    double u, v;
    std::array<double, 8> values;
  };
  std::vector<Point> points;
  for (int v = 30; v < kH - 30; v += 12) {
    for (int u = 30; u < kW - 30; u += 12) {
      Point p{static_cast<double>(u), static_cast<double>(v), {}};
      for (size_t i = 0; i < 8; ++i) {
        p.values[i] = igg.at<cv::Vec3f>(v + kPattern[i][1], u + kPattern[i][0])[0];
      }
      points.push_back(p);
    }
  }
  struct Result {
    FrameDelta delta;
    double cost;
    int skipped;
    bool last_accepted;
  };
  auto solve = [&](bool skip) {
    std::vector<DeltaFrame> d{DeltaFrame(host), DeltaFrame(ToFrameBlock(off, 0.02, 1.0))};
    constexpr int kIterations = 3;
    DeltaCallback callback(&d);
    ceres::Problem::Options po;
    po.evaluation_callback = &callback;
    ceres::Problem pb(po);
    pb.AddParameterBlock(d[0].delta.data(), kFrameTangent);
    pb.AddParameterBlock(d[1].delta.data(), kFrameTangent);
    pb.SetParameterBlockConstant(d[0].delta.data());
    std::vector<double> rho(points.size(), 1.0 / 7.0);
    for (size_t k = 0; k < points.size(); ++k) {
      pb.AddResidualBlock(new DeltaPhotometricCost(&igg, kCam, points[k].u, points[k].v,
                                                   points[k].values, &d[0], &d[1]),
                          nullptr, d[0].delta.data(), d[1].delta.data(), &rho[k]);
      pb.SetParameterBlockConstant(&rho[k]);
    }
    ceres::Solver::Options options;
    options.max_num_iterations = kIterations;
    options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    options.logging_type = ceres::SILENT;
    if (skip) callback.SkipUnusedJacobians(&options);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &pb, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
    EXPECT_EQ(static_cast<int>(summary.iterations.size()), kIterations + 1)
        << "the solve ended before its iteration limit: " << summary.BriefReport();
    return Result{d[1].delta, summary.final_cost, callback.skipped(),
                  summary.iterations.back().step_is_successful};
  };
  const Result full = solve(false), skipped = solve(true);
  ASSERT_TRUE(skipped.last_accepted) << "the case must end on an accepted step";
  EXPECT_EQ(full.skipped, 0);
  EXPECT_EQ(skipped.skipped, 1);
  for (size_t i = 0; i < full.delta.size(); ++i) EXPECT_EQ(skipped.delta[i], full.delta[i]) << i;
  EXPECT_EQ(skipped.cost, full.cost);
  // The solve moved the frame (a solve that did nothing would agree trivially).
  EXPECT_GT(std::abs(full.delta[2]), 1e-3);
}

}  // namespace
}  // namespace devo
