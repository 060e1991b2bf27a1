#include "core/refine/epipolar_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace devo {
namespace {

// The pattern's sum of squared residuals at the pixels `uv` of the target; false outside.
bool PatternCost(const cv::Mat& igg, const std::array<std::array<double, 2>, 8>& uv,
                 const std::array<double, 8>& expected, double* cost) {
  double sum = 0;
  for (size_t i = 0; i < kPattern.size(); ++i) {
    const double u = uv[i][0], v = uv[i][1];
    if (!(u >= 1 && v >= 1 && u <= igg.cols - 2 && v <= igg.rows - 2)) return false;
    float s[3];
    SampleBilinear3(igg, u, v, s);
    const double r = s[0] - expected[i];
    sum += r * r;
  }
  *cost = sum;
  return true;
}

}  // namespace

EpipolarStats SearchPointDepths(KeyframeData* host, double a_h, double b_h,
                                const PyramidLevel& target, double a_t, double b_t,
                                const Pose& target_from_host, const EpipolarOptions& o) {
  EpipolarStats stats;
  const PinholeCamera& cam = target.camera;
  const Eigen::Matrix3d r = target_from_host.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = target_from_host.topRightCorner<3, 1>();
  const double ratio = a_t / std::max(a_h, 1e-9);
  std::vector<double> cost;
  std::vector<bool> inside;
  for (auto& p : host->points) {
    if (!(p.rho_prior > 0) || !(p.sigma_rho > 0)) continue;
    // The target's view of the host pattern under the exposure model.
    std::array<double, 8> expected{};
    for (size_t i = 0; i < kPattern.size(); ++i) expected[i] = ratio * (p.values[i] - b_h) + b_t;
    const double lo = std::max(p.rho_prior - o.sigmas * p.sigma_rho, o.min_rho);
    const double hi = p.rho_prior + o.sigmas * p.sigma_rho;
    if (!(hi > lo)) continue;
    // x(rho) = R ray + rho t (up to scale): the pixel moves along the line as rho does. Each
    // pattern pixel is projected at the point's depth (the pattern zooms and turns with the
    // motion, as a fronto-parallel patch's would).
    std::array<Eigen::Vector3d, 8> rr;
    for (size_t i = 0; i < kPattern.size(); ++i) {
      rr[i] = r * Eigen::Vector3d((p.u + kPattern[i][0] - cam.cx) / cam.fx,
                                  (p.v + kPattern[i][1] - cam.cy) / cam.fy, 1.0);
    }
    // Pattern pixel i's place in the target at inverse depth rho; false behind the camera.
    auto pixel = [&](size_t i, double rho, std::array<double, 2>* uv) {
      const Eigen::Vector3d x = rr[i] + rho * t;
      if (x.z() <= 1e-6) return false;
      *uv = {cam.fx * x.x() / x.z() + cam.cx, cam.fy * x.y() / x.z() + cam.cy};
      return true;
    };
    std::array<std::array<double, 2>, 8> uv;
    auto cost_at = [&](double rho, double* c) {
      for (size_t i = 0; i < kPattern.size(); ++i) {
        if (!pixel(i, rho, &uv[i])) return false;
      }
      return PatternCost(target.igg, uv, expected, c);
    };
    constexpr size_t kCentre = 4;  // kPattern[4] is (0, 0)
    std::array<double, 2> near_end, far_end;
    if (!pixel(kCentre, lo, &near_end) || !pixel(kCentre, hi, &far_end)) continue;
    const double length = std::hypot(far_end[0] - near_end[0], far_end[1] - near_end[1]);
    // A match a pixel off moves rho by (hi - lo) / length: on a line shorter than min_length_px
    // (near the epipole) that is no better than the prior's own sigma.
    if (length < o.min_length_px) continue;
    const int steps = std::clamp(static_cast<int>(std::ceil(2 * length)) + 1, 3, o.max_steps);
    cost.assign(static_cast<size_t>(steps), std::numeric_limits<double>::infinity());
    inside.assign(static_cast<size_t>(steps), false);
    int best = -1;
    for (int k = 0; k < steps; ++k) {
      const double rho = lo + (hi - lo) * k / (steps - 1);
      double c;
      if (!cost_at(rho, &c)) continue;
      cost[static_cast<size_t>(k)] = c;
      inside[static_cast<size_t>(k)] = true;
      if (best < 0 || c < cost[static_cast<size_t>(best)]) best = k;
    }
    if (best < 0) continue;
    ++stats.searched;
    const double step_px = length / (steps - 1);
    const int apart = std::max(2, static_cast<int>(std::ceil(2.0 / std::max(step_px, 1e-9))));
    double second = std::numeric_limits<double>::infinity();
    for (int k = 0; k < steps; ++k) {
      if (std::abs(k - best) > apart && inside[static_cast<size_t>(k)]) {
        second = std::min(second, cost[static_cast<size_t>(k)]);
      }
    }
    // Sub-step: the parabola through the best and its neighbours, costed again there.
    double offset = 0;
    double cb = cost[static_cast<size_t>(best)];
    if (best > 0 && best + 1 < steps && inside[static_cast<size_t>(best) - 1] &&
        inside[static_cast<size_t>(best) + 1]) {
      const double cm = cost[static_cast<size_t>(best) - 1],
                   cp = cost[static_cast<size_t>(best) + 1];
      const double curvature = cm - 2 * cb + cp;
      if (curvature > 0) offset = std::clamp(0.5 * (cm - cp) / curvature, -0.5, 0.5);
      double c;
      if (offset != 0 && cost_at(lo + (hi - lo) * (best + offset) / (steps - 1), &c) && c < cb) {
        cb = c;
      } else {
        offset = 0;
      }
    }
    const bool clear = cb <= 8 * o.max_residual * o.max_residual &&
                       (!std::isfinite(second) || second >= o.min_quality * cb);
    if (!clear) {
      ++stats.ambiguous;
      continue;
    }
    p.rho = lo + (hi - lo) * (best + offset) / (steps - 1);
    ++stats.moved;
  }
  return stats;
}

}  // namespace devo
