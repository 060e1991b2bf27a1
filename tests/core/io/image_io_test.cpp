#include "core/io/image_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "tests/support/error_matchers.h"
#include "tests/support/temp_dir.h"

namespace devo {
namespace {

TEST(DepthPng, RoundTripIsExactToOne256thMetre) {
  testing::TempDir dir;
  cv::Mat depth(4, 5, CV_32FC1);
  for (int i = 0; i < depth.rows * depth.cols; ++i)
    depth.at<float>(i) = 0.5f + 3.37f * static_cast<float>(i);
  depth.at<float>(0) = 0.0f;
  depth.at<float>(1) = std::nanf("");
  depth.at<float>(2) = -3.0f;
  depth.at<float>(3) = 1000.0f;  // clipped to 65535 / 256
  WriteDepthPng(dir / "d.png", depth);
  const cv::Mat raw = cv::imread((dir / "d.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  EXPECT_EQ(raw.at<uint16_t>(4), static_cast<uint16_t>(std::round((0.5f + 3.37f * 4) * 256)));
  const cv::Mat back = ReadDepthPng(dir / "d.png");
  EXPECT_EQ(back.at<float>(0), 0.0f);
  EXPECT_EQ(back.at<float>(1), 0.0f);
  EXPECT_EQ(back.at<float>(2), 0.0f);
  EXPECT_FLOAT_EQ(back.at<float>(3), 65535.0f / 256.0f);
  for (int i = 4; i < depth.rows * depth.cols; ++i)
    EXPECT_NEAR(back.at<float>(i), depth.at<float>(i), 0.5 / 256);
}

TEST(DepthPng, EightBitOrMissingFilesAreErrors) {
  testing::TempDir dir;
  cv::imwrite((dir / "grey.png").string(), cv::Mat(3, 3, CV_8UC1, cv::Scalar(5)));
  EXPECT_INPUT_ERROR(ReadDepthPng(dir / "grey.png"), IoError, 0, "16-bit");
  EXPECT_INPUT_ERROR(ReadDepthPng(dir / "none.png"), IoError, 0, "image not found");
  EXPECT_INPUT_ERROR(ReadColourImage(dir.Write("bad.png", "garbage")), IoError, 0, "cannot decode");
}

TEST(ColourImage, GreyIsReplicatedToThreeChannels) {
  testing::TempDir dir;
  cv::imwrite((dir / "g.png").string(), cv::Mat(2, 2, CV_8UC1, cv::Scalar(77)));
  const cv::Mat c = ReadColourImage(dir / "g.png");
  EXPECT_EQ(c.type(), CV_8UC3);
  EXPECT_EQ(c.at<cv::Vec3b>(1, 1), cv::Vec3b(77, 77, 77));
}

}  // namespace
}  // namespace devo
