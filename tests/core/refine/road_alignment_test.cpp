// The road plane by direct alignment of two keyframes: the pixel cost's Jacobians against
// central differences, and the plane of a rendered street (camera 1.65 m above a flat road)
// recovered from wrong starts, in the units of the motion it is given.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/refine/ceres/road_pixel_cost.h"
#include "core/refine/road_alignment.h"
#include "core/synth/look.h"
#include "core/synth/synthetic_sequence.h"
#include "tests/support/synth_frames.h"

namespace devo {
namespace {

using testing::GreyF;

struct Pair {
  std::shared_ptr<KeyframeData> host, target;
  Pose target_from_host;
  PinholeCamera camera;
  double height = 0;
};

// Frames 0 and `step` of a static synthetic street, their exact relative motion.
Pair MakePair(uint64_t seed, size_t step) {
  const SynthOptions o = testing::StaticStreet(seed, step + 1);
  const SyntheticSequence seq(o);
  const SynthFrame a = seq.Render(0), b = seq.Render(step);
  Pair p;
  p.host = BuildKeyframeData(GreyF(a.image), a.depth_m, 0.01 * a.depth_m, seq.camera(), 3,
                             PointOptions());
  p.target = BuildKeyframeData(GreyF(b.image), b.depth_m, 0.01 * b.depth_m, seq.camera(), 3,
                               PointOptions());
  p.target_from_host = InverseRigid(b.world_from_cam) * a.world_from_cam;
  p.camera = seq.camera();
  p.height = synth::LookByName(o.look).camera_height_m;
  return p;
}

GroundPlane Start(double height, double tilt_deg) {
  GroundPlane s;
  s.height = height;
  s.normal = Eigen::AngleAxisd(tilt_deg * M_PI / 180.0, Eigen::Vector3d::UnitX()) *
             Eigen::Vector3d::UnitY();
  return s;
}

// A smooth target image in closed form (grey levels), and the residual through it: the
// reference the analytic Jacobians are checked against by central differences.
double SmoothImage(double u, double v) {
  return 120.0 + 60.0 * std::sin(0.045 * u + 0.3) * std::cos(0.06 * v) + 0.05 * u;
}

TEST(RoadPixelCost, JacobiansMatchCentralDifferencesOfTheClosedForm) {
  constexpr int kW = 320, kH = 160;
  const PinholeCamera cam{300, 300, 160, 80, kW, kH};
  cv::Mat grey(kH, kW, CV_32F);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) grey.at<float>(y, x) = static_cast<float>(SmoothImage(x, y));
  const PyramidLevel level = BuildPyramid(grey, cam, 1)[0];
  // 1.1 m forward, 0.1 m left, 1.5 deg of yaw; the plane 1.6 m below, tilted a little.
  const RoadWarp warp(
      Eigen::AngleAxisd(1.5 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix(),
      Eigen::Vector3d(0.1, 0.02, -1.1));
  // The basis is orthonormal and orthogonal to the displacement.
  const Eigen::Vector3d c = -warp.r.transpose() * warp.t;
  EXPECT_NEAR((warp.basis.transpose() * warp.basis - Eigen::Matrix2d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR((warp.basis.transpose() * c).norm(), 0, 1e-12);
  const double m[2] = {0.01, 1.0 / 1.6};
  const double e[2] = {0.05, 2.0};
  const double b_h = 3.0, host_value = 97.0;
  int checked = 0;
  for (double u : {60.5, 140.0, 201.25, 262.0}) {
    for (double v : {118.0, 141.5}) {
      const RoadPixel px{Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0),
                         host_value};
      const RoadPixelCost cost(&level, &warp, &px, b_h);
      const auto reference = [&](const double* pp, const double* ee) {
        const Eigen::Vector3d plane = warp.basis * Eigen::Vector2d(pp[0], pp[1]);
        const Eigen::Vector3d p = warp.r * px.ray + warp.t * plane.dot(px.ray);
        return SmoothImage(cam.fx * p.x() / p.z() + cam.cx, cam.fy * p.y() / p.z() + cam.cy) -
               std::exp(ee[0]) * (host_value - b_h) - ee[1];
      };
      double r = 0, jm[2], je[2];
      double* jac[2] = {jm, je};
      const double* params[2] = {m, e};
      ASSERT_TRUE(cost.Evaluate(params, &r, jac));
      ASSERT_FALSE(jm[0] == 0 && jm[1] == 0) << u << "," << v << " not seen";
      EXPECT_NEAR(r, reference(m, e), 0.05);  // bilinear against the closed form
      const double h = 1e-6;
      for (int k = 0; k < 2; ++k) {
        double mp[2] = {m[0], m[1]}, mm[2] = {m[0], m[1]};
        mp[k] += h;
        mm[k] -= h;
        const double fd = (reference(mp, e) - reference(mm, e)) / (2 * h);
        // The image's central-difference gradient against the closed form's: within 1 %.
        EXPECT_NEAR(jm[k], fd, 0.01 * std::abs(fd) + 0.05) << u << "," << v << " p" << k;
      }
      for (int k = 0; k < 2; ++k) {
        double ep[2] = {e[0], e[1]}, em[2] = {e[0], e[1]};
        ep[k] += h;
        em[k] -= h;
        EXPECT_NEAR(je[k], (reference(m, ep) - reference(m, em)) / (2 * h), 1e-5)
            << "exposure " << k;
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 8);
}

TEST(RoadAlignment, RecoversTheRoadsHeightOnEightStreets) {
  // Starts 7 % high and 6 % low (in a run: the refined points' plane), each pair of frames
  // 2 m apart. The synthetic road's texture is faint blotches, lane marks and kerbs: one pair
  // gives the height to a few per cent, the median of eight to 2 %.
  for (double start : {1.07, 0.94}) {
    std::vector<double> heights;
    for (uint64_t seed = 41; seed <= 48; ++seed) {
      const Pair p = MakePair(seed, 2);
      const GroundPlane g = AlignRoadPlane(*p.host, 1, 0, *p.target, 1, 0, p.target_from_host,
                                           Start(start * p.height, 0), RoadRegion::Of(p.camera),
                                           RoadAlignmentOptions());
      ASSERT_TRUE(g.found) << "seed " << seed << ": " << g.reason;
      EXPECT_NEAR(g.height, p.height, 0.05 * p.height) << "seed " << seed << ", start " << start;
      EXPECT_LT(g.tilt_deg, 1.0);  // pitch from the motion, roll held
      EXPECT_GT(g.inliers, 0.6 * g.points);
      EXPECT_GT(g.points, 500);
      heights.push_back(g.height);
    }
    std::sort(heights.begin(), heights.end());
    EXPECT_NEAR(0.5 * (heights[3] + heights[4]), 1.65, 0.02 * 1.65) << "start " << start;
  }
}

TEST(RoadAlignment, HeightHypothesesReachAFarStart) {
  // 30 % high and 25 % low, beyond the depth gate (off here) and the pyramid's basin: the
  // coarsest level's hypotheses start the solve near it.
  const Pair p = MakePair(43, 2);
  RoadAlignmentOptions o;
  o.depth_gate = 0;
  for (double start : {1.3, 0.75}) {
    const GroundPlane g = AlignRoadPlane(*p.host, 1, 0, *p.target, 1, 0, p.target_from_host,
                                         Start(start * p.height, 0), RoadRegion::Of(p.camera), o);
    ASSERT_TRUE(g.found) << "start " << start << ": " << g.reason;
    EXPECT_NEAR(g.height, p.height, 0.02 * p.height) << "start " << start;
  }
}

TEST(RoadAlignment, ThePlanesDistanceIsInTheUnitsOfTheMotion) {
  // A reconstruction at 0.4 of the metric scale: the same images, the translation and the
  // depth 0.4 m a metre. The plane's distance comes out at 0.4 x 1.65 m, which is what the
  // camera height corrects.
  Pair p = MakePair(43, 2);
  p.target_from_host.topRightCorner<3, 1>() *= 0.4;
  p.host->depth_m *= 0.4;
  const GroundPlane g = AlignRoadPlane(*p.host, 1, 0, *p.target, 1, 0, p.target_from_host,
                                       Start(1.05 * 0.4 * p.height, 0), RoadRegion::Of(p.camera),
                                       RoadAlignmentOptions());
  ASSERT_TRUE(g.found) << g.reason;
  EXPECT_NEAR(g.height, 0.4 * p.height, 0.02 * 0.4 * p.height);
}

TEST(RoadAlignment, AnExposureChangeBetweenTheKeyframesIsAbsorbed) {
  Pair p = MakePair(43, 2);
  // The target 30 % brighter plus 12 grey levels (its gradients with it), the exposures given
  // as the unchanged 1, 0: the pair's exposure is free in the solve.
  for (PyramidLevel& l : p.target->pyramid) {
    cv::Mat brighter = l.igg * 1.3;
    brighter.forEach<cv::Vec3f>([](cv::Vec3f& px, const int*) { px[0] += 12.0F; });
    l.igg = brighter;
  }
  const GroundPlane g =
      AlignRoadPlane(*p.host, 1, 0, *p.target, 1, 0, p.target_from_host, Start(1.05 * p.height, 0),
                     RoadRegion::Of(p.camera), RoadAlignmentOptions());
  ASSERT_TRUE(g.found) << g.reason;
  EXPECT_NEAR(g.height, p.height, 0.02 * p.height);
}

TEST(RoadAlignment, RefusesWithoutAMotionToSeeTheRoadBy) {
  Pair p = MakePair(45, 1);
  p.target_from_host.topRightCorner<3, 1>() *= 0.01;  // 1 cm: no parallax to speak of
  const GroundPlane g =
      AlignRoadPlane(*p.host, 1, 0, *p.target, 1, 0, p.target_from_host, Start(p.height, 0),
                     RoadRegion::Of(p.camera), RoadAlignmentOptions());
  EXPECT_FALSE(g.found);
  EXPECT_NE(g.reason.find("baseline"), std::string::npos) << g.reason;
}

}  // namespace
}  // namespace devo
