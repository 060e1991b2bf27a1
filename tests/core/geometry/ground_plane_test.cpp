#include "core/geometry/ground_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace devo {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Road points of the plane n . X = h (n tilted by `pitch_deg` about x), with gaussian noise
// along the normal, plus `outliers` points of a wall and a car roof above it.
std::vector<Eigen::Vector3d> Road(double h, double pitch_deg, int n, double noise, int outliers,
                                  Eigen::Vector3d* normal) {
  const double a = pitch_deg * kPi / 180.0;
  *normal = Eigen::Vector3d(0, std::cos(a), std::sin(a));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> x(-4, 4), z(4, 20);
  std::normal_distribution<double> e(0, noise);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    // A point with the given x and z on the plane, then moved along the normal by the noise.
    const double xi = x(rng), zi = z(rng);
    const double yi = (h - normal->z() * zi) / normal->y();
    pts.emplace_back(Eigen::Vector3d(xi, yi, zi) + e(rng) * *normal);
  }
  std::uniform_real_distribution<double> wy(-2, 1.0);
  for (int i = 0; i < outliers; ++i) pts.emplace_back(3.0, wy(rng), z(rng));  // a wall at x = 3
  return pts;
}

TEST(GroundPlane, RecoversHeightAndNormalThroughOutliers) {
  Eigen::Vector3d n;
  const auto pts = Road(1.65, 2.0, 600, 0.02, 300, &n);
  const GroundPlane p = FitGroundPlane(pts, {}, GroundPlaneOptions{});
  ASSERT_TRUE(p.found) << p.reason;
  EXPECT_NEAR(p.height, 1.65, 0.01);
  EXPECT_GT(p.normal.dot(n), std::cos(0.3 * kPi / 180.0));
  EXPECT_NEAR(p.tilt_deg, 2.0, 0.3);
  EXPECT_GE(p.inliers, 560);  // the road's points (2 sigma of noise is inside the band) ...
  EXPECT_LE(p.inliers, 650);  // ... and not the wall's
}

TEST(GroundPlane, ScalesWithTheReconstruction) {
  // A reconstruction 3x too large gives a plane 3x too high: the ratio to the known height
  // is the scale correction.
  Eigen::Vector3d n;
  auto pts = Road(1.65, -1.0, 400, 0.01, 100, &n);
  for (auto& p : pts) p *= 3.0;
  const GroundPlane p = FitGroundPlane(pts, {}, GroundPlaneOptions{});
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.height, 3 * 1.65, 0.03);
}

TEST(GroundPlane, RefusesAPlaneTooTiltedOrTooSmall) {
  Eigen::Vector3d n;
  const auto steep = Road(1.65, 30.0, 400, 0.01, 0, &n);
  const GroundPlane a = FitGroundPlane(steep, {}, GroundPlaneOptions{});
  EXPECT_FALSE(a.found);
  EXPECT_FALSE(a.reason.empty());
  const auto few = Road(1.65, 0.0, 10, 0.01, 0, &n);
  EXPECT_FALSE(FitGroundPlane(few, {}, GroundPlaneOptions{}).found);
  // Mostly a wall: the road is too small a share of the points.
  const auto walls = Road(1.65, 0.0, 40, 0.01, 600, &n);
  EXPECT_FALSE(FitGroundPlane(walls, {}, GroundPlaneOptions{}).found);
}

TEST(GroundPlane, WeightsDecideBetweenTwoPlanes) {
  // Two level planes (a road at 1.65 m and a kerb-top at 1.45 m), equal in number: the one
  // with the larger weights wins.
  Eigen::Vector3d n;
  auto road = Road(1.65, 0.0, 300, 0.005, 0, &n);
  auto kerb = Road(1.45, 0.0, 300, 0.005, 0, &n);
  std::vector<Eigen::Vector3d> pts = road;
  pts.insert(pts.end(), kerb.begin(), kerb.end());
  std::vector<double> w(pts.size(), 1.0);
  for (size_t i = 0; i < road.size(); ++i) w[i] = 4.0;
  GroundPlaneOptions o;
  o.inlier_share_of_height = 0.04;  // 7 cm: the planes are 20 cm apart
  o.min_inlier_share = 0.3;
  const GroundPlane a = FitGroundPlane(pts, w, o);
  ASSERT_TRUE(a.found);
  EXPECT_NEAR(a.height, 1.65, 0.01);
  for (size_t i = 0; i < road.size(); ++i) w[i] = 0.25;
  const GroundPlane b = FitGroundPlane(pts, w, o);
  ASSERT_TRUE(b.found);
  EXPECT_NEAR(b.height, 1.45, 0.01);
}

TEST(GroundPlane, LevelFitKeepsTheNormalAndFitsTheHeightAlone) {
  Eigen::Vector3d n;
  const auto pts = Road(1.65, 0.0, 600, 0.02, 300, &n);
  GroundPlaneOptions o;
  o.level = true;
  const GroundPlane p = FitGroundPlane(pts, {}, o);
  ASSERT_TRUE(p.found) << p.reason;
  EXPECT_NEAR(p.height, 1.65, 0.005);
  EXPECT_EQ(p.normal, Eigen::Vector3d::UnitY());
  EXPECT_EQ(p.tilt_deg, 0.0);
  EXPECT_GE(p.inliers, 560);
  EXPECT_LE(p.inliers, 650);
  // A tilted road is not level: the level fit takes the heights where the points are
  // (z 4..20 m, 1 deg: y = (1.65 - sin(1 deg) z) / cos(1 deg), mean over z ~1.45 m), the
  // free fit the plane's distance to the camera.
  const auto tilted = Road(1.65, 1.0, 600, 0.005, 0, &n);
  const GroundPlane free_fit = FitGroundPlane(tilted, {}, GroundPlaneOptions{});
  const GroundPlane level_fit = FitGroundPlane(tilted, {}, o);
  ASSERT_TRUE(free_fit.found && level_fit.found);
  EXPECT_NEAR(free_fit.height, 1.65, 0.005);
  double mean_y = 0;
  for (const auto& q : tilted) mean_y += q.y() / static_cast<double>(tilted.size());
  EXPECT_NEAR(level_fit.height, mean_y, 0.03);  // the mean of its inliers' heights
  EXPECT_LT(level_fit.height, 1.55);
}

TEST(GroundPlane, LevelFitResistsACompressedDepthThatFakesATilt) {
  // A level road 1.65 m below a KITTI-like camera (f 720 px, principal row 173, 1242 x 375),
  // sampled every 4th pixel of the lower image as FitGroundPlaneToDepth does (rows from 234),
  // seen through a depth whose range is compressed about 8 m (z' = 8 (z / 8)^0.7, as a
  // network's on real frames: near road too far, far road too near). The compressed road
  // rises with distance, so the free fit tilts and its height, extrapolated to the camera, is
  // far off; the level fit stays near the heights the points have.
  const double f = 720, cy = 173, h = 1.65;
  std::vector<Eigen::Vector3d> pts;
  for (int v = 234; v < 375; v += 4) {
    for (int u = -372; u < 372; u += 4) {
      const double z = f * h / (v - cy);
      const Eigen::Vector3d x(u * z / f, h, z);
      pts.push_back(x * (8.0 * std::pow(z / 8.0, 0.7) / z));
    }
  }
  GroundPlaneOptions o;
  o.max_tilt_deg = 15;
  const GroundPlane free_fit = FitGroundPlane(pts, {}, o);
  o.level = true;
  const GroundPlane level_fit = FitGroundPlane(pts, {}, o);
  ASSERT_TRUE(free_fit.found && level_fit.found);
  EXPECT_GT(free_fit.tilt_deg, 2.0);
  EXPECT_GT(std::abs(free_fit.height / h - 1), 2 * std::abs(level_fit.height / h - 1))
      << free_fit.height << " " << level_fit.height;
}

}  // namespace
}  // namespace devo
