// What the direct backend keeps of a frame: an image pyramid with its gradients (for the
// tracker and the window), and for a keyframe its selected points with their inverse depths,
// each under the network's depth as a prior (D3VO). Built once when a frame enters, never per
// window. Solver-free.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/matx.hpp>

#include "core/geometry/pinhole_camera.h"

namespace devo {

/// DSO's 8-pixel pattern around a point (du, dv).
inline constexpr std::array<std::array<int, 2>, 8> kPattern{
    {{0, -2}, {-1, -1}, {1, -1}, {-2, 0}, {0, 0}, {2, 0}, {-1, 1}, {0, 2}}};

struct PyramidLevel {
  cv::Mat igg;  ///< CV_32FC3: grey level, d/du, d/dv (central differences)
  PinholeCamera camera;
};

/// Level 0 is the given image; each further level halves it (area average).
std::vector<PyramidLevel> BuildPyramid(const cv::Mat& grey, const PinholeCamera& camera,
                                       int levels);

/// Bilinear sample of a CV_32FC3 image at (u, v); false outside [0, w-1] x [0, h-1]. Inline:
/// the photometric residuals call it 8 times a block, in every solver iteration.
inline bool SampleBilinear3(const cv::Mat& igg, double u, double v, float out[3]) {
  if (!(u >= 0 && v >= 0 && u <= igg.cols - 1 && v <= igg.rows - 1)) return false;
  const int x = std::min(static_cast<int>(u), igg.cols - 2);
  const int y = std::min(static_cast<int>(v), igg.rows - 2);
  const float fx = static_cast<float>(u - x), fy = static_cast<float>(v - y);
  const auto* r0 = igg.ptr<cv::Vec3f>(y) + x;
  const auto* r1 = igg.ptr<cv::Vec3f>(y + 1) + x;
  const float w00 = (1 - fx) * (1 - fy), w10 = fx * (1 - fy), w01 = (1 - fx) * fy, w11 = fx * fy;
  for (int c = 0; c < 3; ++c) {
    out[c] = w00 * r0[0][c] + w10 * r0[1][c] + w01 * r1[0][c] + w11 * r1[1][c];
  }
  return true;
}

struct PointOptions {
  int cell_px = 24;                     ///< one point per cell x cell block (highest gradient)
  double gradient_threshold = 8;        ///< minimum gradient magnitude (grey levels per pixel)
  double max_depth_m = 80;              ///< farther points are not used
  double min_relative_sigma = 0.01;     ///< floor of sigma_depth / depth
  double default_relative_sigma = 0.1;  ///< sigma_depth / depth without an uncertainty map
};

struct DirectPoint {
  double u = 0, v = 0;            ///< pixel at level 0
  double rho = 0;                 ///< inverse depth (1/m): the estimate, refined by the window
  double rho_prior = 0;           ///< the network's inverse depth
  double sigma_rho = 0;           ///< its standard deviation (from the network's uncertainty)
  std::array<float, 8> values{};  ///< host grey levels of the pattern at level 0
};

struct KeyframeData {
  std::vector<PyramidLevel> pyramid;
  cv::Mat depth_m;  ///< the network's (or exact) depth at level 0, CV_32FC1 (0: none)
  std::vector<DirectPoint> points;
};

/// Whether a point at depth z seen at level-0 pixel (u, v) is hidden in a keyframe with depth
/// map `depth_m` (CV_32FC1, (u, v) inside it): the map has no depth at the rounded pixel, or its
/// depth d disagrees by more than `threshold` (|z - d| / (z + d)). The window's and the tracking
/// reference's occlusion test.
inline bool HiddenIn(const cv::Mat& depth_m, double u, double v, double z, double threshold) {
  const double d =
      depth_m.at<float>(static_cast<int>(std::lround(v)), static_cast<int>(std::lround(u)));
  return !(d > 0) || std::abs(z - d) / (z + d) > threshold;
}

/// Selects points (per cell the highest gradient above the threshold, with a valid depth) and
/// builds the pyramid. `uncertainty_m` may be empty.
std::shared_ptr<KeyframeData> BuildKeyframeData(const cv::Mat& grey, const cv::Mat& depth_m,
                                                const cv::Mat& uncertainty_m,
                                                const PinholeCamera& camera, int levels,
                                                const PointOptions& options);

/// The host grey levels of point p's pattern at pyramid level `level` (level 0: its stored
/// values; coarser: bilinear samples around its pixel there, clamped to the image).
std::array<double, 8> PatternAtLevel(const KeyframeData& keyframe, const DirectPoint& p, int level);

/// The pixel at pyramid level `level` of a level-0 pixel coordinate.
inline double AtLevel(double x, int level) {
  const double s = 1.0 / static_cast<double>(1 << level);
  return (x + 0.5) * s - 0.5;
}

}  // namespace devo
