#include "core/eval/plots.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "tests/support/temp_dir.h"

namespace devo {
namespace {

TEST(Plots, WritesDecodablePngsWithBothPaths) {
  Trajectory gt, est;
  for (int i = 0; i < 1200; ++i) {
    const double a = i * 0.004;
    gt.world_from_cam.push_back(
        MakePose(Eigen::Matrix3d::Identity(), {200 * std::sin(a), 0, 200 * (1 - std::cos(a))}));
    est.world_from_cam.push_back(
        MakePose(Eigen::Matrix3d::Identity(), {205 * std::sin(a), 0, 190 * (1 - std::cos(a))}));
  }
  const auto e = EvaluateSequence(gt, est, {}, "09");
  testing::TempDir dir;
  const auto files = WriteEvaluationPlots(dir.path(), e);
  ASSERT_EQ(files.size(), 5u);  // path, tl, rl, tv, rv
  for (const auto& f : files) {
    const cv::Mat img = cv::imread(f.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << f;
    EXPECT_GE(img.cols, 800);
  }
  const cv::Mat path = cv::imread((dir / "09_path.png").string(), cv::IMREAD_COLOR);
  // Red (ground truth) and blue (estimate) pixels are both drawn.
  cv::Mat red, blue;
  cv::inRange(path, cv::Scalar(0, 0, 150), cv::Scalar(90, 90, 255), red);
  cv::inRange(path, cv::Scalar(150, 30, 0), cv::Scalar(255, 120, 90), blue);
  EXPECT_GT(cv::countNonZero(red), 500);
  EXPECT_GT(cv::countNonZero(blue), 500);
}

}  // namespace
}  // namespace devo
