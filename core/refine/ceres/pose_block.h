// Parameter blocks of the Ceres backend. A pose is world_from_cam as 7 numbers
// [tx ty tz qx qy qz qw] (Eigen's quaternion storage), perturbed in the tangent space
// delta = [v, w]: t' = t + v, q' = q * Exp(w) (rotation in the camera's own axes). A frame
// block is a keyframe's whole state in one block: its pose, then its affine exposure
// [log a, b] (9 numbers, tangent [v, w, log a, b]): one block per keyframe instead of two
// halves the blocks each photometric residual touches, and so the block pairs the Schur
// elimination and the Jacobian evaluation go through.
//
// Cost functions of this backend give their Jacobians directly with respect to delta, in
// the ambient layout with the quaternion's w column zero: a pose's tangent in the first 6 of
// its 7 columns, a frame's in columns 0-5 and 7-8 of 9. The manifolds' PlusJacobian is the
// matching selection ([I6; 0] for a pose): Ceres multiplies the two and obtains the tangent
// Jacobian (the scheme VINS-Mono uses). Costs written for automatic differentiation over the
// ambient numbers go through TangentCost, which applies the true PlusJacobian.
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <vector>

#include "core/geometry/se3.h"

namespace devo {

constexpr int kPoseSize = 7;
constexpr int kPoseTangent = 6;
using PoseBlock = std::array<double, kPoseSize>;
constexpr int kFrameSize = 9;
constexpr int kFrameTangent = 8;
using FrameBlock = std::array<double, kFrameSize>;

inline PoseBlock ToBlock(const Pose& p) {
  Eigen::Quaterniond q(Eigen::Matrix3d(p.topLeftCorner<3, 3>()));
  q.normalize();
  return {p(0, 3), p(1, 3), p(2, 3), q.x(), q.y(), q.z(), q.w()};
}

inline Pose FromBlock(const double* b) {
  const Eigen::Quaterniond q(b[6], b[3], b[4], b[5]);
  Pose p = Pose::Identity();
  p.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
  p.topRightCorner<3, 1>() = Eigen::Vector3d(b[0], b[1], b[2]);
  return p;
}

/// A frame block of a pose and its exposure (log a, b).
inline FrameBlock ToFrameBlock(const Pose& p, double log_a, double b) {
  const PoseBlock pose = ToBlock(p);
  FrameBlock f{};
  std::copy(pose.begin(), pose.end(), f.begin());
  f[7] = log_a;
  f[8] = b;
  return f;
}

/// The cross-product matrix [v]x (Hat(v) w = v x w).
inline Eigen::Matrix3d Hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

/// Exp of a rotation vector as a unit quaternion.
inline Eigen::Quaterniond QuatExp(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  if (theta < 1e-12)
    return Eigen::Quaterniond(1, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z()).normalized();
  const Eigen::Vector3d axis = w / theta;
  return Eigen::Quaterniond(Eigen::AngleAxisd(theta, axis));
}

/// Log of a unit quaternion as a rotation vector (the shorter way round).
inline Eigen::Vector3d QuatLog(Eigen::Quaterniond q) {
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return 2.0 * std::atan2(s, q.w()) * v / s;
}

class PoseManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kPoseSize; }
  int TangentSize() const override { return kPoseTangent; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// A frame block: the pose as PoseManifold, the exposure Euclidean.
class FrameManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return kFrameSize; }
  int TangentSize() const override { return kFrameTangent; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

/// d(ambient)/d(tangent) at x, 7x6 row-major: the true derivative of Plus at delta = 0.
void TruePlusJacobian(const double* x, double* jacobian);

/// Wraps a cost function over ambient pose or frame blocks (automatic differentiation) so
/// that its Jacobians of the blocks marked as poses (7 numbers) or frames (9) are given in this
/// backend's layout.
class TangentCost final : public ceres::CostFunction {
 public:
  TangentCost(ceres::CostFunction* inner, std::vector<bool> is_pose);
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  std::unique_ptr<ceres::CostFunction> inner_;
  std::vector<bool> is_pose_;
};

}  // namespace devo
