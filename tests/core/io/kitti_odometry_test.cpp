#include "core/io/kitti_odometry.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include <opencv2/imgcodecs.hpp>

#include "core/io/trajectory_io.h"
#include "tests/support/error_matchers.h"
#include "tests/support/shared_data.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

constexpr const char* kExcerpt = "kitti_odometry_06_excerpt";

TEST(KittiOdometry, OpensTheRealExcerptFromItsRootWithGreyFallback) {
  DEVO_REQUIRE_SHARED(kExcerpt);
  const auto seq = KittiOdometrySequence::Open(testing::SharedData(kExcerpt), "06");
  EXPECT_EQ(seq.id(), "06");
  EXPECT_EQ(seq.size(), 51u);
  EXPECT_EQ(seq.camera_index(), 0);  // image_2 is absent: grey image_0
  EXPECT_TRUE(seq.grey());
  EXPECT_EQ(seq.camera().width, 1226);
  EXPECT_EQ(seq.camera().height, 370);
  EXPECT_DOUBLE_EQ(seq.camera().fx, 707.0912);
  ASSERT_EQ(seq.timestamps_s().size(), 51u);
  EXPECT_NEAR(seq.timestamps_s()[1], 0.1044989, 1e-12);
  const cv::Mat frame = seq.LoadImage(50);
  EXPECT_EQ(frame.type(), CV_8UC3);
  EXPECT_EQ(frame.cols, 1226);
  // Grey replicated: all three channels equal.
  cv::Mat ch[3];
  cv::split(frame, ch);
  EXPECT_EQ(cv::norm(ch[0], ch[2], cv::NORM_INF), 0.0);
  ASSERT_TRUE(seq.GroundTruthPath().has_value());
  EXPECT_EQ(ReadTrajectory(*seq.GroundTruthPath()).size(), 51u);
}

TEST(KittiOdometry, OpensASequenceFolderDirectlyAndFindsGroundTruth) {
  DEVO_REQUIRE_SHARED(kExcerpt);
  const auto seq =
      KittiOdometrySequence::Open(testing::SharedData(kExcerpt) / "sequences/06", "", {1, true});
  EXPECT_EQ(seq.id(), "06");
  EXPECT_EQ(seq.camera_index(), 1);
  EXPECT_TRUE(seq.GroundTruthPath().has_value());
}

TEST(KittiOdometry, WithoutFallbackAMissingColourFolderIsAnError) {
  DEVO_REQUIRE_SHARED(kExcerpt);
  EXPECT_INPUT_ERROR(KittiOdometrySequence::Open(testing::SharedData(kExcerpt), "06", {2, false}),
                     IoError, 0, "image folder not found");
}

class SmallSequence : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_.Write("sequences/00/calib.txt",
               "P0: 100 0 32 0 0 100 12 0 0 0 1 0\nP2: 100 0 32 4 0 100 12 0 0 0 1 0\n");
    dir_.Write("sequences/00/times.txt", "0\n0.1\n0.2\n");
    for (int i = 0; i < 3; ++i) WriteFrame(i, cv::Size(64, 24));
  }
  void WriteFrame(int i, cv::Size size) {
    std::filesystem::create_directories(dir_ / "sequences/00/image_2");
    cv::imwrite((dir_ / cv::format("sequences/00/image_2/%06d.png", i)).string(),
                cv::Mat(size, CV_8UC3, cv::Scalar(10, 20, 30 + i)));
  }
  testing::TempDir dir_;
};

TEST_F(SmallSequence, ReadsColourFramesLazily) {
  const auto seq = KittiOdometrySequence::Open(dir_.path(), "00");
  EXPECT_EQ(seq.size(), 3u);
  EXPECT_FALSE(seq.grey());
  EXPECT_EQ(seq.LoadImage(2).at<cv::Vec3b>(0, 0)[2], 32);
  EXPECT_FALSE(seq.GroundTruthPath().has_value());
  // Lazy: a frame corrupted after opening is reported when it is read, naming the frame.
  dir_.Write("sequences/00/image_2/000001.png", "not a png");
  EXPECT_INPUT_ERROR(seq.LoadImage(1), IoError, 0, "frame 1: cannot decode image");
}

TEST_F(SmallSequence, FrameOfAnotherSizeIsNamed) {
  WriteFrame(1, cv::Size(65, 24));
  const auto seq = KittiOdometrySequence::Open(dir_.path(), "00");
  EXPECT_INPUT_ERROR(seq.LoadImage(1), IoError, 0,
                     "frame 1 is 65x24, but the sequence's first frame is 64x24");
}

TEST_F(SmallSequence, MissingFrameAndTimesMismatchAreErrors) {
  std::filesystem::remove(dir_ / "sequences/00/image_2/000001.png");
  EXPECT_INPUT_ERROR(KittiOdometrySequence::Open(dir_.path(), "00"), IoError, 0,
                     "frame 1 is missing");
  WriteFrame(1, cv::Size(64, 24));
  dir_.Write("sequences/00/times.txt", "0\n0.1\n");
  EXPECT_INPUT_ERROR(KittiOdometrySequence::Open(dir_.path(), "00"), IoError, 0,
                     "2 timestamps but 3 images");
  dir_.Write("sequences/00/times.txt", "0\n0.1\nlater\n");
  EXPECT_INPUT_ERROR(KittiOdometrySequence::Open(dir_.path(), "00"), IoError, 3,
                     "'later' is not a number");
}

TEST_F(SmallSequence, AbsentProjectionRowIsAnErrorNamingCalib) {
  dir_.Write("sequences/00/calib.txt", "P0: 100 0 32 0 0 100 12 0 0 0 1 0\n");
  EXPECT_INPUT_ERROR(KittiOdometrySequence::Open(dir_.path(), "00"), IoError, 0,
                     "calib.txt: no P2 row");
}

TEST_F(SmallSequence, UnknownSequenceIsAnError) {
  EXPECT_INPUT_ERROR(KittiOdometrySequence::Open(dir_.path(), "07"), IoError, 0,
                     "sequence folder not found");
  EXPECT_INPUT_ERROR(KittiOdometrySequence::Open(dir_.path()), IoError, 0, "give the sequence id");
}

}  // namespace
}  // namespace devo
