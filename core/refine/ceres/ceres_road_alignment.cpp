// The Ceres implementation of AlignRoadPlane (road_alignment.h): per pyramid level one small
// problem, the plane m = n / d (3) and the pair's exposure (log gain ratio, target offset: 2),
// one residual a host pixel (road_pixel_cost.h), Huber-robust (cars and kerbs in the road
// region are outliers).
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/refine/ceres/road_pixel_cost.h"
#include "core/refine/road_alignment.h"

namespace devo {
namespace {

// The host's textured road pixels at one level, thinned by a stride to at most max_pixels.
std::vector<RoadPixel> RoadPixels(const PyramidLevel& level, int level_index,
                                  const RoadRegion& region, const RoadAlignmentOptions& o,
                                  const cv::Mat& depth, const PinholeCamera& camera0,
                                  const Eigen::Vector3d& normal, double height) {
  const cv::Mat& igg = level.igg;
  const int row0 =
      std::clamp(static_cast<int>(std::ceil(AtLevel(region.row0, level_index))), 1, igg.rows - 1);
  const int col0 =
      std::clamp(static_cast<int>(std::ceil(AtLevel(region.col0, level_index))), 1, igg.cols - 1);
  const int col1 =
      std::clamp(static_cast<int>(std::floor(AtLevel(region.col1, level_index))), 1, igg.cols - 1);
  const double g2 = o.min_gradient * o.min_gradient;
  std::vector<cv::Point> textured;
  for (int v = row0; v < igg.rows - 1; ++v) {
    const auto* row = igg.ptr<cv::Vec3f>(v);
    for (int u = col0; u < col1; ++u) {
      const double gx = row[u][1], gy = row[u][2];
      if (gx * gx + gy * gy < g2) continue;
      if (o.depth_gate > 0 && !depth.empty()) {
        // The keyframe's own depth at the pixel (level 0) within the gate of the start's plane.
        const double u0 = (u + 0.5) * (1 << level_index) - 0.5,
                     v0 = (v + 0.5) * (1 << level_index) - 0.5;
        const int iu = std::clamp(static_cast<int>(std::lround(u0)), 0, depth.cols - 1);
        const int iv = std::clamp(static_cast<int>(std::lround(v0)), 0, depth.rows - 1);
        const double d = depth.at<float>(iv, iu);
        if (!(d > 0) || !std::isfinite(d)) continue;
        const Eigen::Vector3d x = camera0.Backproject(u0, v0, d);
        if (std::abs(normal.dot(x) - height) > o.depth_gate * height) continue;
      }
      textured.emplace_back(u, v);
    }
  }
  const size_t stride =
      std::max<size_t>(1, (textured.size() + static_cast<size_t>(o.max_pixels) - 1) /
                              static_cast<size_t>(o.max_pixels));
  const PinholeCamera& c = level.camera;
  std::vector<RoadPixel> out;
  out.reserve(textured.size() / stride + 1);
  for (size_t i = 0; i < textured.size(); i += stride) {
    const cv::Point& q = textured[i];
    out.push_back({Eigen::Vector3d((q.x - c.cx) / c.fx, (q.y - c.cy) / c.fy, 1.0),
                   static_cast<double>(igg.ptr<cv::Vec3f>(q.y)[q.x][0])});
  }
  return out;
}

// The pixels that land in the target at plane m at least `margin` pixels inside its border
// (those near it would leave the image at a plane a little off, and take their cost along).
std::vector<RoadPixel> InView(const std::vector<RoadPixel>& pixels, const PyramidLevel& target,
                              const RoadWarp& warp, const Eigen::Vector3d& m, double margin) {
  const PinholeCamera& c = target.camera;
  std::vector<RoadPixel> out;
  out.reserve(pixels.size());
  for (const RoadPixel& px : pixels) {
    const double along = m.dot(px.ray);
    const Eigen::Vector3d q = warp.r * px.ray + warp.t * along;
    if (!(along > 0) || !(q.z() > 1e-9)) continue;
    const double u = c.fx * q.x() / q.z() + c.cx, v = c.fy * q.y() / q.z() + c.cy;
    if (u >= margin && v >= margin && u <= c.width - 1 - margin && v <= c.height - 1 - margin)
      out.push_back(px);
  }
  return out;
}

// Mean Huber cost per pixel at plane m and exposure e (a pixel not seen costs as a residual of
// 2 huber).
double Cost(const std::vector<RoadPixel>& pixels, const PyramidLevel& target, const RoadWarp& warp,
            double b_h, const Eigen::Vector3d& m, const double e[2], double huber) {
  const ceres::HuberLoss loss(huber);
  double sum = 0;
  for (const RoadPixel& p : pixels) {
    double r = 2 * huber;
    RoadPixelCost(&target, &warp, &p, b_h).Residual(m, e, &r);
    double rho[3];
    loss.Evaluate(r * r, rho);
    sum += rho[0];
  }
  return pixels.empty() ? HUGE_VAL : sum / static_cast<double>(pixels.size());
}

}  // namespace

GroundPlane AlignRoadPlane(const KeyframeData& host, double host_a, double host_b,
                           const KeyframeData& target, double target_a, double target_b,
                           const Pose& target_from_host, const GroundPlane& start,
                           const RoadRegion& region, const RoadAlignmentOptions& o) {
  GroundPlane out;
  const int levels = std::min(
      {o.levels, static_cast<int>(host.pyramid.size()), static_cast<int>(target.pyramid.size())});
  if (levels < 1) {
    out.reason = "no pyramid";
    return out;
  }
  if (!(start.height > 0) || !std::isfinite(start.height)) {
    out.reason = "no starting height";
    return out;
  }
  const RoadWarp warp(target_from_host.topLeftCorner<3, 3>(),
                      target_from_host.topRightCorner<3, 1>());
  if (warp.t.norm() < o.min_baseline_share * start.height) {
    out.reason = "the baseline to the next keyframe is too short";
    return out;
  }
  // The start's distance on the basis' second axis (the normal orthogonal to the motion, no
  // roll: road_pixel_cost.h), turned towards the start's normal; p[0] stays 0.
  const Eigen::Vector2d side = warp.basis.transpose() * start.normal;
  if (!(side.norm() > 0)) {
    out.reason = "the camera moved along the start's normal";
    return out;
  }
  Eigen::Vector2d p(0, (side[1] >= 0 ? 1.0 : -1.0) / start.height);
  // The gate's plane: the start's, in the depth's units.
  const Eigen::Vector3d gate_normal = start.normal.normalized();
  const double gate_height = start.height;
  double exposure[2] = {std::log(std::max(target_a, 1e-6)) - std::log(std::max(host_a, 1e-6)),
                        target_b};
  ceres::HuberLoss huber(o.huber);
  ceres::Solver::Options options;
  options.max_num_iterations = o.max_iterations;
  options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  options.num_threads = 1;
  options.logging_type = ceres::SILENT;
  // One level's problem over its textured road pixels; `exposure_only` holds the plane.
  const auto solve = [&](const std::vector<RoadPixel>& pixels, int level, bool exposure_only) {
    ceres::Problem::Options po;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    problem.AddParameterBlock(p.data(), 2);
    problem.AddParameterBlock(exposure, 2);
    for (const RoadPixel& px : pixels) {
      problem.AddResidualBlock(
          new RoadPixelCost(&target.pyramid[level], &warp, &px, host_b, 2 * o.huber), &huber,
          p.data(), exposure);
    }
    if (exposure_only) {
      problem.SetParameterBlockConstant(p.data());
    } else {
      problem.SetManifold(p.data(), new ceres::SubsetManifold(2, {0}));  // no roll
    }
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    return summary.IsSolutionUsable() && p.allFinite() && std::isfinite(exposure[0]) &&
           std::isfinite(exposure[1]);
  };
  // On the coarsest level: the pair's exposure at the start's plane, then height hypotheses
  // (the plane's parallax moves the near road by many pixels: a start 20 % off lies outside
  // the basin of the pyramid alone), the cheapest starting the solve.
  const auto textured = [&](int level) {
    return RoadPixels(host.pyramid[level], level, region, o, host.depth_m, host.pyramid[0].camera,
                      gate_normal, gate_height);
  };
  const int coarsest = levels - 1;
  const std::vector<RoadPixel> coarse = textured(coarsest);
  if (coarse.size() < 8 || !solve(coarse, coarsest, true)) {
    out.reason = "too few textured road pixels at level " + std::to_string(coarsest);
    return out;
  }
  // Height hypotheses about the current plane on a level (costed, the cheapest kept).
  const auto scan = [&](const std::vector<RoadPixel>& pixels, int level, int count, double step) {
    const Eigen::Vector2d p0 = p;
    double best =
        Cost(pixels, target.pyramid[level], warp, host_b, warp.basis * p0, exposure, o.huber);
    for (int k = -count; k <= count; ++k) {
      if (k == 0) continue;
      const Eigen::Vector2d pk = p0 * std::exp(-k * step);
      const double c =
          Cost(pixels, target.pyramid[level], warp, host_b, warp.basis * pk, exposure, o.huber);
      if (c < best) {
        best = c;
        p = pk;
      }
    }
  };
  std::vector<RoadPixel> finest;
  for (int level = coarsest; level >= 0; --level) {
    std::vector<RoadPixel> pixels =
        InView(level == coarsest ? coarse : textured(level), target.pyramid[level], warp,
               warp.basis * p, o.margin_px / static_cast<double>(1 << level));
    if (pixels.size() < 8) {
      out.reason = "too few textured road pixels at level " + std::to_string(level);
      return out;
    }
    const int finer = coarsest - level;
    if (finer == 0) {
      scan(pixels, level, o.height_hypotheses, o.hypothesis_step);
    } else {
      scan(pixels, level, 4, o.hypothesis_step / (1 << finer));
    }
    if (!solve(pixels, level, false)) {
      out.reason = "the solve failed at level " + std::to_string(level);
      return out;
    }
    if (level == 0) finest = std::move(pixels);
  }
  // Quality at the finest level.
  const Eigen::Vector3d m = warp.basis * p;
  int seen = 0, inliers = 0;
  for (const RoadPixel& px : finest) {
    double r = 0;
    if (!RoadPixelCost(&target.pyramid[0], &warp, &px, host_b).Residual(m, exposure, &r)) continue;
    ++seen;
    inliers += std::abs(r) < o.huber ? 1 : 0;
  }
  out.points = seen;
  out.inliers = inliers;
  const double inverse = m.norm();
  if (!(inverse > 0)) {
    out.reason = "the plane went to infinity";
    return out;
  }
  out.normal = m / inverse;
  out.height = 1.0 / inverse;
  out.tilt_deg = std::acos(std::clamp(out.normal.y(), -1.0, 1.0)) * 180.0 / M_PI;
  if (seen < o.min_pixels) {
    out.reason = "too few road pixels seen in the next keyframe";
  } else if (inliers < o.min_inlier_share * seen) {
    out.reason = "too few road pixels agree with the plane";
  } else if (out.tilt_deg > o.max_tilt_deg) {
    out.reason = "the aligned plane is tilted beyond the bound";
  } else {
    out.found = true;
  }
  return out;
}

}  // namespace devo
