// Images with ground-truth depth for eval-depth and calibrate: KITTI raw (projected Velodyne
// PNGs; a split file or every frame that has one) or synthetic sequences (exact depth_2 maps).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"

namespace devo::app {

struct DepthItem {
  std::function<cv::Mat()> image, depth;
  PinholeCamera camera;
};

/// The items of `data`: a synthetic root (sequences/NN with depth_2/; `seqs` empty: all, every
/// `every`-th frame) or a KITTI raw root (`split` empty: every frame with a depth PNG). Throws
/// IoError naming what is missing.
std::vector<DepthItem> DepthItems(const std::filesystem::path& data, const std::string& split,
                                  const std::vector<std::string>& seqs, int every);

}  // namespace devo::app
