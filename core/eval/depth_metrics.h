// Depth error metrics of the Eigen protocol (evaluation.md): valid pixels 1e-3 < gt <
// max_depth inside the Garg crop, per-image median scaling, prediction clamped to
// [1e-3, max_depth], the seven errors per image, then averaged over images.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

namespace devo {

struct DepthEvalOptions {
  double min_depth_m = 1e-3;
  double max_depth_m = 80.0;
  bool garg_crop = true;
  bool median_scaling = true;
};

struct DepthErrors {
  double abs_rel = 0, sq_rel = 0, rmse = 0, rmse_log = 0, a1 = 0, a2 = 0, a3 = 0;
  int images = 0;
  /// Per image: median(gt) / median(prediction), applied with median scaling (without, it
  /// says how far from metric the prediction is); pooled: the mean ratio.
  double median_scale = 1.0;
  double median_scale_std = 0.0;
  long long pixels = 0;
};

/// Errors of one image: `gt_m` and `pred_m` CV_32F of one size (metres; gt 0 = none).
/// Returns images = 0 when no pixel is valid.
DepthErrors ComputeDepthErrors(const cv::Mat& gt_m, const cv::Mat& pred_m,
                               const DepthEvalOptions& options);

/// Means over the images (each image weighs the same), with the scale ratio's mean and std.
DepthErrors PoolDepthErrors(const std::vector<DepthErrors>& per_image);

/// The table as papers print it.
std::string FormatDepthErrors(const DepthErrors& errors);

}  // namespace devo
