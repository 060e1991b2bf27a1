// One road pixel's photometric residual under the plane-induced homography of a host
// keyframe's road plane into the next keyframe, with analytic Jacobians:
//   r = I_t(pi(K (R x + t (m . x)))) - exp(la) (I_h - b_h) - b_t
// x the host pixel's ray K^-1 (u, v, 1), (R, t) target_from_host, m = n / d the plane (its
// unit normal over its distance, host camera). The camera moves parallel to the road between
// two keyframes, so m is orthogonal to the camera's displacement: m = B p with B an
// orthonormal basis of that plane (3 x 2). Parameter blocks: p (2) and (la, b_t) (2).
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "core/refine/keyframe_data.h"

namespace devo {

struct RoadPixel {
  Eigen::Vector3d ray;  ///< K^-1 (u, v, 1) at the level
  double value;         ///< host grey level
};

/// target_from_host's rotation and translation (P = R x + t (m . x)), and the basis B of the
/// planes m = B p whose normal is orthogonal to the camera's displacement -R^T t.
struct RoadWarp {
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  Eigen::Matrix<double, 3, 2> basis;
  RoadWarp(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
      : r(rotation), t(translation) {
    const Eigen::Vector3d c = (-rotation.transpose() * translation).normalized();
    // The camera's x axis (right) made orthogonal to c (its y axis for a sideways motion).
    const Eigen::Vector3d e =
        std::abs(c.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    basis.col(0) = (e - e.dot(c) * c).normalized();
    basis.col(1) = c.cross(basis.col(0)).normalized();
  }
};

class RoadPixelCost final : public ceres::SizedCostFunction<1, 2, 2> {
 public:
  /// `unseen`: the residual of a pixel that is not seen at the parameters (outside the target
  /// image, or the plane behind a camera), with no Jacobian: a step that pushes pixels out of
  /// the image costs them as outliers rather than dropping their cost.
  RoadPixelCost(const PyramidLevel* target, const RoadWarp* warp, const RoadPixel* pixel,
                double b_h, double unseen = 0)
      : target_(target), warp_(warp), pixel_(pixel), b_h_(b_h), unseen_(unseen) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Vector3d m = warp_->basis * Eigen::Map<const Eigen::Vector2d>(parameters[0]);
    const double la = parameters[1][0], b_t = parameters[1][1];
    float s[3];
    Eigen::Vector3d p;
    if (!Project(m, &p, s)) {
      residuals[0] = unseen_;
      if (jacobians != nullptr) {
        if (jacobians[0] != nullptr) std::fill(jacobians[0], jacobians[0] + 2, 0.0);
        if (jacobians[1] != nullptr) std::fill(jacobians[1], jacobians[1] + 2, 0.0);
      }
      return true;
    }
    const double gain = std::exp(la);
    residuals[0] = s[0] - gain * (pixel_->value - b_h_) - b_t;
    if (jacobians == nullptr) return true;
    if (jacobians[0] != nullptr) {
      // d r / d p = (g . dpi/dP) t x^T B, g the target's gradient.
      const PinholeCamera& c = target_->camera;
      const double iz = 1.0 / p.z();
      const Eigen::Vector3d g(s[1] * c.fx * iz, s[2] * c.fy * iz,
                              -(s[1] * c.fx * p.x() + s[2] * c.fy * p.y()) * iz * iz);
      const double gt = g.dot(warp_->t);
      const Eigen::Vector2d jp = gt * (warp_->basis.transpose() * pixel_->ray);
      jacobians[0][0] = jp[0];
      jacobians[0][1] = jp[1];
    }
    if (jacobians[1] != nullptr) {
      jacobians[1][0] = -gain * (pixel_->value - b_h_);
      jacobians[1][1] = -1.0;
    }
    return true;
  }

  /// The residual at plane m and exposure e = (la, b_t), no Jacobian; false where the pixel
  /// is not seen.
  bool Residual(const Eigen::Vector3d& m, const double e[2], double* r) const {
    Eigen::Vector3d p;
    float s[3];
    if (!Project(m, &p, s)) return false;
    *r = s[0] - std::exp(e[0]) * (pixel_->value - b_h_) - e[1];
    return true;
  }

  // The target sample (grey, d/du, d/dv) where the pixel lands; false where it is not seen.
  bool Project(const Eigen::Vector3d& m, Eigen::Vector3d* p, float s[3]) const {
    const double along = m.dot(pixel_->ray);
    *p = warp_->r * pixel_->ray + warp_->t * along;
    if (!(along > 0) || !(p->z() > 1e-9)) return false;  // the plane behind either camera
    const PinholeCamera& c = target_->camera;
    const double u = c.fx * p->x() / p->z() + c.cx, v = c.fy * p->y() / p->z() + c.cy;
    return SampleBilinear3(target_->igg, u, v, s);
  }

 private:
  const PyramidLevel* target_;
  const RoadWarp* warp_;
  const RoadPixel* pixel_;
  double b_h_;
  double unseen_;
};

}  // namespace devo
