#include "core/geometry/pinhole_camera.h"

#include <gtest/gtest.h>

namespace devo {
namespace {

PinholeCamera Kitti() { return {718.856, 718.856, 607.1928, 185.2157, 1241, 376}; }

TEST(PinholeCamera, ProjectInvertsBackproject) {
  const PinholeCamera cam = Kitti();
  for (double u : {0.0, 100.5, 1240.0}) {
    for (double v : {0.0, 200.25, 375.0}) {
      const Eigen::Vector3d p = cam.Backproject(u, v, 12.5);
      EXPECT_DOUBLE_EQ(p.z(), 12.5);
      const auto uv = cam.Project(p);
      ASSERT_TRUE(uv.has_value());
      EXPECT_NEAR(uv->x(), u, 1e-9);
      EXPECT_NEAR(uv->y(), v, 1e-9);
    }
  }
}

TEST(PinholeCamera, PointsBehindTheCameraDoNotProject) {
  EXPECT_FALSE(Kitti().Project(Eigen::Vector3d(0, 0, -1)).has_value());
  EXPECT_FALSE(Kitti().Project(Eigen::Vector3d(1, 0, 0)).has_value());
}

TEST(PinholeCamera, ResizingKeepsImageCornersAndRays) {
  const PinholeCamera cam = Kitti();
  const PinholeCamera small = cam.Resized(640, 192);
  // The outer edges of the image (-0.5 and size-0.5) map onto each other.
  const Eigen::Vector3d ray = cam.Backproject(-0.5, cam.height - 0.5, 1.0);
  const auto uv = small.Project(ray);
  ASSERT_TRUE(uv.has_value());
  EXPECT_NEAR(uv->x(), -0.5, 1e-9);
  EXPECT_NEAR(uv->y(), small.height - 0.5, 1e-9);
  EXPECT_NEAR(small.fx, cam.fx * 640.0 / 1241.0, 1e-12);
  EXPECT_TRUE(small.Contains({639, 191}));
  EXPECT_FALSE(small.Contains({639.5, 0}));
}

}  // namespace
}  // namespace devo
