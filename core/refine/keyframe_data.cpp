#include "core/refine/keyframe_data.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "core/common/error.h"

namespace devo {
namespace {

cv::Mat WithGradients(const cv::Mat& grey) {
  cv::Mat out(grey.size(), CV_32FC3);
  const int w = grey.cols, h = grey.rows;
  for (int y = 0; y < h; ++y) {
    const float* row = grey.ptr<float>(y);
    const float* up = grey.ptr<float>(std::max(y - 1, 0));
    const float* down = grey.ptr<float>(std::min(y + 1, h - 1));
    auto* o = out.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      const int l = std::max(x - 1, 0), r = std::min(x + 1, w - 1);
      o[x] = cv::Vec3f(row[x], 0.5f * (row[r] - row[l]), 0.5f * (down[x] - up[x]));
    }
  }
  return out;
}

}  // namespace

std::vector<PyramidLevel> BuildPyramid(const cv::Mat& grey, const PinholeCamera& camera,
                                       int levels) {
  DEVO_CHECK(grey.type() == CV_32FC1, "grey must be CV_32F");
  DEVO_CHECK(grey.cols == camera.width && grey.rows == camera.height,
             "the image and the camera must have the same size");
  std::vector<PyramidLevel> out;
  cv::Mat current = grey;
  PinholeCamera cam = camera;
  for (int l = 0; l < std::max(levels, 1); ++l) {
    if (l > 0) {
      const int w = std::max(current.cols / 2, 1), h = std::max(current.rows / 2, 1);
      cv::Mat half;
      cv::resize(current, half, cv::Size(w, h), 0, 0, cv::INTER_AREA);
      current = half;
      cam = camera.Resized(w, h);
    }
    out.push_back({WithGradients(current), cam});
  }
  return out;
}

std::array<double, 8> PatternAtLevel(const KeyframeData& keyframe, const DirectPoint& p,
                                     int level) {
  std::array<double, 8> v{};
  if (level == 0) {
    for (size_t i = 0; i < kPattern.size(); ++i) v[i] = p.values[i];
    return v;
  }
  const cv::Mat& igg = keyframe.pyramid[static_cast<size_t>(level)].igg;
  const double u = AtLevel(p.u, level), w = AtLevel(p.v, level);
  for (size_t i = 0; i < kPattern.size(); ++i) {
    float s[3] = {0, 0, 0};
    SampleBilinear3(igg, std::clamp(u + kPattern[i][0], 0.0, igg.cols - 1.0),
                    std::clamp(w + kPattern[i][1], 0.0, igg.rows - 1.0), s);
    v[i] = s[0];
  }
  return v;
}

std::shared_ptr<KeyframeData> BuildKeyframeData(const cv::Mat& grey, const cv::Mat& depth_m,
                                                const cv::Mat& uncertainty_m,
                                                const PinholeCamera& camera, int levels,
                                                const PointOptions& o) {
  DEVO_CHECK(depth_m.type() == CV_32FC1 && depth_m.size() == grey.size(),
             "depth must be CV_32F of the image size");
  auto kf = std::make_shared<KeyframeData>();
  kf->pyramid = BuildPyramid(grey, camera, levels);
  kf->depth_m = depth_m.isContinuous() ? depth_m : depth_m.clone();
  const cv::Mat& igg = kf->pyramid[0].igg;
  const int cell = std::max(o.cell_px, 4);
  const float threshold2 = static_cast<float>(o.gradient_threshold * o.gradient_threshold);
  for (int y0 = 4; y0 + 4 < grey.rows; y0 += cell) {
    for (int x0 = 4; x0 + 4 < grey.cols; x0 += cell) {
      float best = threshold2;
      int bx = -1, by = -1;
      for (int y = y0; y < std::min(y0 + cell, grey.rows - 4); ++y) {
        const auto* g = igg.ptr<cv::Vec3f>(y);
        const float* d = depth_m.ptr<float>(y);
        for (int x = x0; x < std::min(x0 + cell, grey.cols - 4); ++x) {
          if (!(d[x] > 0) || d[x] > o.max_depth_m) continue;
          const float m2 = g[x][1] * g[x][1] + g[x][2] * g[x][2];
          if (m2 > best) {
            best = m2;
            bx = x;
            by = y;
          }
        }
      }
      if (bx < 0) continue;
      DirectPoint p;
      p.u = bx;
      p.v = by;
      const double z = depth_m.at<float>(by, bx);
      double sigma_z = o.default_relative_sigma * z;
      if (!uncertainty_m.empty()) {
        const double s = uncertainty_m.at<float>(by, bx);
        sigma_z = std::isfinite(s) ? s : sigma_z;
      }
      sigma_z = std::max(sigma_z, o.min_relative_sigma * z);
      p.rho = p.rho_prior = 1.0 / z;
      p.sigma_rho = sigma_z / (z * z);
      for (size_t i = 0; i < kPattern.size(); ++i) {
        p.values[i] = grey.at<float>(by + kPattern[i][1], bx + kPattern[i][0]);
      }
      kf->points.push_back(p);
    }
  }
  return kf;
}

}  // namespace devo
