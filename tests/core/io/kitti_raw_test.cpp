#include "core/io/kitti_raw.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "tests/support/error_matchers.h"
#include "tests/support/shared_data.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

constexpr const char* kDrive = "kitti_raw_tiny/2011_09_26/2011_09_26_drive_0023_sync";

TEST(KittiRaw, ReadsImagesCalibrationAndProjectedDepth) {
  DEVO_REQUIRE_SHARED(kDrive);
  const KittiRawDrive drive = KittiRawDrive::Open(testing::SharedData(kDrive), 2);
  EXPECT_EQ(drive.frames(), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(drive.camera().width, 1242);
  EXPECT_EQ(drive.camera().height, 375);
  EXPECT_DOUBLE_EQ(drive.camera().fx, 721.5377);
  EXPECT_DOUBLE_EQ(drive.camera().cy, 172.854);
  const cv::Mat image = drive.LoadImage(3);
  EXPECT_EQ(image.type(), CV_8UC3);
  const cv::Mat depth = drive.LoadDepth(3);
  ASSERT_EQ(depth.type(), CV_32FC1);
  const int valid = cv::countNonZero(depth > 0);
  EXPECT_GT(valid, 10000);  // ~19k Velodyne returns a frame
  EXPECT_LT(valid, 40000);
  double lo = 0, hi = 0;
  cv::minMaxLoc(depth, &lo, &hi, nullptr, nullptr, depth > 0);
  EXPECT_GT(lo, 0.5);
  EXPECT_LT(hi, 120.0);
}

TEST(KittiRaw, RightCameraUsesItsOwnCalibration) {
  DEVO_REQUIRE_SHARED(kDrive);
  const KittiRawDrive drive = KittiRawDrive::Open(testing::SharedData(kDrive), 3);
  EXPECT_TRUE(drive.DepthPath(0).has_value());
  EXPECT_FALSE(drive.DepthPath(99).has_value());
  EXPECT_INPUT_ERROR(drive.LoadDepth(99), IoError, 0, "no projected depth for frame 99");
}

TEST(SplitFile, ParsesMonodepthLinesAndRejectsMalformedOnes) {
  testing::TempDir dir;
  const auto refs = ReadSplitFile(dir.Write("s.txt",
                                            "2011_09_26/2011_09_26_drive_0001_sync 0000000001 l\n"
                                            "2011_09_26/2011_09_26_drive_0001_sync 17 r\n"));
  ASSERT_EQ(refs.size(), 2u);
  EXPECT_EQ(refs[0].folder, "2011_09_26/2011_09_26_drive_0001_sync");
  EXPECT_EQ(refs[0].frame, 1);
  EXPECT_EQ(refs[0].camera, 2);
  EXPECT_EQ(refs[1].camera, 3);
  EXPECT_INPUT_ERROR(ReadSplitFile(dir.Write("a.txt", "a 1 l\nb 2\n")), IoError, 2, "expected");
  EXPECT_INPUT_ERROR(ReadSplitFile(dir.Write("b.txt", "a x1 l\n")), IoError, 1,
                     "not a frame number");
  EXPECT_INPUT_ERROR(ReadSplitFile(dir.Write("c.txt", "a 1 left\n")), IoError, 1, "side must be");
  EXPECT_INPUT_ERROR(ReadSplitFile(dir.Write("d.txt", "\n")), IoError, 0, "no entries");
  // Found by fuzz_split: a 10-digit frame beyond int range threw std::out_of_range.
  EXPECT_INPUT_ERROR(ReadSplitFile(dir.Write("e.txt", "a 8000000001 l\n")), IoError, 1,
                     "not a frame number");
}

}  // namespace
}  // namespace devo
