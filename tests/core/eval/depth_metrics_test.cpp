#include "core/eval/depth_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/common/error.h"

namespace devo {
namespace {

TEST(DepthMetrics, HandWorkedTwoPixels) {
  // gt {10, 20}, pred {5, 10}: median scaling x2 makes it exact.
  cv::Mat gt = (cv::Mat_<float>(1, 2) << 10.f, 20.f);
  cv::Mat pred = (cv::Mat_<float>(1, 2) << 5.f, 10.f);
  DepthEvalOptions o;
  o.garg_crop = false;
  DepthErrors e = ComputeDepthErrors(gt, pred, o);
  EXPECT_DOUBLE_EQ(e.median_scale, 2.0);
  EXPECT_NEAR(e.abs_rel, 0.0, 1e-12);
  EXPECT_EQ(e.a1, 1.0);
  // Without scaling: abs_rel = (5/10 + 10/20) / 2 = 0.5; sq_rel = (25/10 + 100/20) / 2 = 3.75;
  // rmse = sqrt((25 + 100) / 2); rmse_log = log 2; every ratio is 2, above 1.25^3 = 1.953,
  // so a1 = a2 = a3 = 0.
  o.median_scaling = false;
  e = ComputeDepthErrors(gt, pred, o);
  EXPECT_NEAR(e.abs_rel, 0.5, 1e-12);
  EXPECT_NEAR(e.sq_rel, 3.75, 1e-12);
  EXPECT_NEAR(e.rmse, std::sqrt(62.5), 1e-9);
  EXPECT_NEAR(e.rmse_log, std::log(2.0), 1e-9);
  EXPECT_EQ(e.a1, 0.0);
  EXPECT_EQ(e.a2, 0.0);
  EXPECT_EQ(e.a3, 0.0);
}

TEST(DepthMetrics, CropCapAndInvalidPixels) {
  cv::Mat gt(100, 100, CV_32F, cv::Scalar(0));
  cv::Mat pred(100, 100, CV_32F, cv::Scalar(10));
  gt.at<float>(10, 50) = 5;   // above the Garg crop (rows from 40): ignored
  gt.at<float>(60, 50) = 10;  // inside
  gt.at<float>(70, 50) = 90;  // beyond the 80 m cap: ignored
  DepthEvalOptions o;
  o.median_scaling = false;
  const DepthErrors e = ComputeDepthErrors(gt, pred, o);
  EXPECT_EQ(e.pixels, 1);
  EXPECT_NEAR(e.abs_rel, 0.0, 1e-12);
  const DepthErrors none = ComputeDepthErrors(cv::Mat(10, 10, CV_32F, cv::Scalar(0)),
                                              cv::Mat(10, 10, CV_32F, cv::Scalar(1)), o);
  EXPECT_EQ(none.images, 0);
}

TEST(DepthMetrics, PoolingAveragesImagesEqually) {
  DepthErrors a, b;
  a.abs_rel = 0.1;
  a.images = 1;
  a.pixels = 10;
  b.abs_rel = 0.3;
  b.images = 1;
  b.pixels = 1000;
  const DepthErrors p = PoolDepthErrors({a, b});
  EXPECT_NEAR(p.abs_rel, 0.2, 1e-12);
  EXPECT_EQ(p.images, 2);
  EXPECT_THROW(PoolDepthErrors({DepthErrors{}}), DataError);
}

}  // namespace
}  // namespace devo
