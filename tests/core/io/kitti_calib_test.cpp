#include "core/io/kitti_calib.h"

#include <gtest/gtest.h>

#include "tests/support/error_matchers.h"
#include "tests/support/shared_data.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

TEST(KittiOdometryCalib, ReadsTheRowsThatArePresentAndNamesTheAbsentOnes) {
  DEVO_REQUIRE_SHARED("kitti_odometry_06_excerpt/sequences/06/calib.txt");
  const auto path = testing::SharedData("kitti_odometry_06_excerpt/sequences/06/calib.txt");
  const KittiOdometryCalib calib = KittiOdometryCalib::Read(path);
  EXPECT_TRUE(calib.HasProjection(0));
  EXPECT_TRUE(calib.HasProjection(1));
  EXPECT_FALSE(calib.HasProjection(2));
  EXPECT_FALSE(calib.HasVeloToCam());
  const PinholeCamera cam = calib.Camera(0, 1226, 370);
  EXPECT_DOUBLE_EQ(cam.fx, 707.0912);
  EXPECT_DOUBLE_EQ(cam.cx, 601.8873);
  EXPECT_DOUBLE_EQ(cam.cy, 183.1104);
  // Camera 1 sits 0.537 m to the right of camera 0 (-fx * b = -379.8145).
  EXPECT_NEAR(calib.CentreInCam0(1).x(), 379.8145 / 707.0912, 1e-12);
  EXPECT_INPUT_ERROR(calib.Projection(2), IoError, 0, "no P2 row, needed for camera 2");
  EXPECT_INPUT_ERROR(calib.VeloToCam(), IoError, 0, "no Tr row");
}

TEST(KittiOdometryCalib, MalformedRowsNameTheirLine) {
  testing::TempDir dir;
  const std::string p0 = "P0: 700 0 600 0 0 700 180 0 0 0 1 0\n";
  EXPECT_INPUT_ERROR(
      KittiOdometryCalib::Read(dir.Write("a.txt", p0 + "P1: 700 0 600 0 0 700 180 0 0 0 1\n"))
          .Projection(1),
      IoError, 2, "row P1 has 11 numbers, expected 12");
  EXPECT_INPUT_ERROR(KittiOdometryCalib::Read(dir.Write("b.txt", p0 + "P1 700 0\n")), IoError, 2,
                     "expected 'KEY: values'");
  EXPECT_INPUT_ERROR(KittiOdometryCalib::Read(dir.Write("c.txt", p0 + "P2: 1 2 x\n")), IoError, 2,
                     "'x' is not a number");
  EXPECT_INPUT_ERROR(KittiOdometryCalib::Read(dir.Write("d.txt", p0 + p0)), IoError, 2,
                     "appears twice");
  EXPECT_INPUT_ERROR(KittiOdometryCalib::Read(dir.Write("e.txt", "")), IoError, 0,
                     "no calibration rows");
  EXPECT_INPUT_ERROR(
      KittiOdometryCalib::Read(dir.Write("f.txt", "P0: 0 0 0 0 0 0 0 0 0 0 0 0\n")).Projection(0),
      IoError, 1, "not a rectified projection");
}

TEST(KittiRawCamToCam, ReadsRectifiedProjectionsAndSizes) {
  DEVO_REQUIRE_SHARED("kitti_raw_tiny/2011_09_26/calib_cam_to_cam.txt");
  const auto calib =
      KittiRawCamToCam::Read(testing::SharedData("kitti_raw_tiny/2011_09_26/calib_cam_to_cam.txt"));
  const Matrix34d p2 = calib.RectifiedProjection(2);
  EXPECT_DOUBLE_EQ(p2(0, 0), 721.5377);
  EXPECT_DOUBLE_EQ(p2(0, 3), 44.85728);
  EXPECT_EQ(calib.RectifiedSize(2), Eigen::Vector2i(1242, 375));
  const PinholeCamera half = calib.Camera(2, 621, 187);
  EXPECT_NEAR(half.fx, 721.5377 * 0.5, 1e-9);
}

TEST(KittiRawCamToCam, NonPositiveRectifiedSizeIsAnInputError) {
  // Found by fuzz_calib: a negative S_rect reached a DEVO_CHECK inside PinholeCamera::Resized.
  testing::TempDir dir;
  const auto calib = KittiRawCamToCam::Read(dir.Write(
      "c.txt", "calib_time: x\nS_rect_03: 1242 -75\nP_rect_03: 721 0 609 0 0 721 172 0 0 0 1 0\n"));
  EXPECT_INPUT_ERROR(calib.Camera(3, 640, 192), IoError, 2,
                     "S_rect_03 must be two positive whole numbers");
}

}  // namespace
}  // namespace devo
