// Tensors of synthetic frames for the training tests: intrinsics, poses and images in the
// layouts the losses take.
#pragma once

#include <torch/torch.h>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"
#include "core/geometry/se3.h"

namespace devo::testing {

/// [1, 3, 3] float intrinsics of `c`.
inline torch::Tensor Intrinsics(const PinholeCamera& c) {
  return torch::tensor({{c.fx, 0.0, c.cx}, {0.0, c.fy, c.cy}, {0.0, 0.0, 1.0}}, torch::kFloat32)
      .unsqueeze(0);
}

/// [1, 4, 4] float matrix of `p`.
inline torch::Tensor FromPose(const Pose& p) {
  torch::Tensor t = torch::empty({1, 4, 4});
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) t[0][r][c] = static_cast<float>(p(r, c));
  }
  return t;
}

/// [1, 3, H, W] RGB in [0, 1] of a CV_8UC3 BGR image.
inline torch::Tensor FromImage(const cv::Mat& bgr) {
  cv::Mat f;
  bgr.convertTo(f, CV_32FC3, 1.0 / 255);
  return torch::from_blob(f.data, {f.rows, f.cols, 3}, torch::kFloat32)
      .permute({2, 0, 1})
      .flip(0)
      .unsqueeze(0)
      .clone();
}

/// [1, 1, H, W] of a CV_32FC1 image.
inline torch::Tensor FromDepth(const cv::Mat& depth) {
  return torch::from_blob(depth.data, {1, 1, depth.rows, depth.cols}, torch::kFloat32).clone();
}

}  // namespace devo::testing
