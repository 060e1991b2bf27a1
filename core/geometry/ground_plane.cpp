#include "core/geometry/ground_plane.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Eigenvalues>

namespace devo {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Plane {
  Eigen::Vector3d n;
  double h = 0;
};

// Orients n towards +y and returns false where the plane is too tilted or behind the camera.
bool Orient(const GroundPlaneOptions& o, Plane* p) {
  if (p->n.y() < 0) {
    p->n = -p->n;
    p->h = -p->h;
  }
  const double cos_max = std::cos(o.max_tilt_deg * kPi / 180.0);
  return p->n.y() >= cos_max && p->h > 0;
}

// Sum of the weights of the points within the inlier band, and their count.
double Score(const std::vector<Eigen::Vector3d>& pts, const std::vector<double>& w, const Plane& p,
             double share, int* count) {
  const double band = share * p.h;
  double s = 0;
  int n = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (std::abs(p.n.dot(pts[i]) - p.h) <= band) {
      s += w[i];
      ++n;
    }
  }
  *count = n;
  return s;
}

// Weighted total least squares on the inliers of `p`: the normal is the eigenvector of the
// weighted scatter with the smallest eigenvalue, the plane passes through the weighted mean.
bool Refit(const std::vector<Eigen::Vector3d>& pts, const std::vector<double>& w, double share,
           bool level, Plane* p) {
  const double band = share * p->h;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double sw = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (std::abs(p->n.dot(pts[i]) - p->h) > band) continue;
    mean += w[i] * pts[i];
    sw += w[i];
  }
  if (!(sw > 0)) return false;
  mean /= sw;
  if (level) {
    p->h = p->n.dot(mean);
    return true;
  }
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < pts.size(); ++i) {
    if (std::abs(p->n.dot(pts[i]) - p->h) > band) continue;
    const Eigen::Vector3d d = pts[i] - mean;
    scatter += w[i] * d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  p->n = eig.eigenvectors().col(0).normalized();
  p->h = p->n.dot(mean);
  return true;
}

}  // namespace

RoadRegion RoadRegion::Of(const PinholeCamera& cam) {
  RoadRegion r;
  r.row0 = std::ceil(cam.cy + 0.3 * (cam.height - cam.cy));
  r.col0 = 0.2 * cam.width;
  r.col1 = 0.8 * cam.width;
  return r;
}

GroundPlane FitGroundPlane(const std::vector<Eigen::Vector3d>& points,
                           const std::vector<double>& weights, const GroundPlaneOptions& options) {
  GroundPlane out;
  out.points = static_cast<int>(points.size());
  std::vector<double> w = weights;
  if (w.empty()) w.assign(points.size(), 1.0);
  if (w.size() != points.size()) {
    out.reason = "one weight per point is needed";
    return out;
  }
  if (out.points < std::max(3, options.min_inliers)) {
    out.reason = "too few points with depth in the lower image";
    return out;
  }
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<size_t> pick(0, points.size() - 1);
  Plane best;
  double best_score = -1;
  for (int it = 0; it < options.iterations; ++it) {
    Plane p;
    if (options.level) {
      p.n = Eigen::Vector3d::UnitY();
      p.h = points[pick(rng)].y();
      if (!(p.h > 0)) continue;
    } else {
      const size_t i = pick(rng), j = pick(rng), k = pick(rng);
      if (i == j || j == k || i == k) continue;
      p.n = (points[j] - points[i]).cross(points[k] - points[i]);
      const double len = p.n.norm();
      if (!(len > 1e-12)) continue;
      p.n /= len;
      p.h = p.n.dot(points[i]);
      if (!Orient(options, &p)) continue;
    }
    int count = 0;
    const double s = Score(points, w, p, options.inlier_share_of_height, &count);
    if (s > best_score) {
      best_score = s;
      best = p;
    }
  }
  if (best_score < 0) {
    out.reason = "no plane within the tilt limit of the camera's down axis";
    return out;
  }
  // Two refits, each on the inliers of the plane before (the band follows the refined height).
  for (int round = 0; round < 2; ++round) {
    Plane refined = best;
    if (!Refit(points, w, options.inlier_share_of_height, options.level, &refined) ||
        !Orient(options, &refined)) {
      break;
    }
    best = refined;
  }
  int count = 0;
  Score(points, w, best, options.inlier_share_of_height, &count);
  out.normal = best.n;
  out.height = best.h;
  out.tilt_deg = std::acos(std::clamp(best.n.y(), -1.0, 1.0)) * 180.0 / kPi;
  out.inliers = count;
  if (count < options.min_inliers ||
      count < options.min_inlier_share * static_cast<double>(out.points)) {
    out.reason = "the best plane holds too few of the lower image's points";
    return out;
  }
  out.found = true;
  return out;
}

}  // namespace devo
