#include "core/refine/ceres/pose_block.h"

#include <algorithm>
#include <utility>

namespace devo {

bool PoseManifold::Plus(const double* x, const double* delta, double* out) const {
  for (int i = 0; i < 3; ++i) out[i] = x[i] + delta[i];
  const Eigen::Quaterniond q(x[6], x[3], x[4], x[5]);
  const Eigen::Quaterniond r =
      (q * QuatExp(Eigen::Vector3d(delta[3], delta[4], delta[5]))).normalized();
  out[3] = r.x();
  out[4] = r.y();
  out[5] = r.z();
  out[6] = r.w();
  return true;
}

bool PoseManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> j(jacobian);
  j.setZero();
  j.topRows<6>().setIdentity();
  return true;
}

bool PoseManifold::Minus(const double* y, const double* x, double* out) const {
  for (int i = 0; i < 3; ++i) out[i] = y[i] - x[i];
  const Eigen::Quaterniond qx(x[6], x[3], x[4], x[5]), qy(y[6], y[3], y[4], y[5]);
  const Eigen::Vector3d w = QuatLog(qx.conjugate() * qy);
  for (int i = 0; i < 3; ++i) out[3 + i] = w[i];
  return true;
}

bool PoseManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> j(jacobian);
  j.setZero();
  j.leftCols<6>().setIdentity();
  return true;
}

bool FrameManifold::Plus(const double* x, const double* delta, double* out) const {
  PoseManifold().Plus(x, delta, out);
  out[7] = x[7] + delta[6];
  out[8] = x[8] + delta[7];
  return true;
}

bool FrameManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, kFrameSize, kFrameTangent, Eigen::RowMajor>> j(jacobian);
  j.setZero();
  j.topLeftCorner<6, 6>().setIdentity();
  j.bottomRightCorner<2, 2>().setIdentity();
  return true;
}

bool FrameManifold::Minus(const double* y, const double* x, double* out) const {
  PoseManifold().Minus(y, x, out);
  out[6] = y[7] - x[7];
  out[7] = y[8] - x[8];
  return true;
}

bool FrameManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, kFrameTangent, kFrameSize, Eigen::RowMajor>> j(jacobian);
  j.setZero();
  j.topLeftCorner<6, 6>().setIdentity();
  j.bottomRightCorner<2, 2>().setIdentity();
  return true;
}

void TruePlusJacobian(const double* x, double* jacobian) {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> j(jacobian);
  j.setZero();
  j.topLeftCorner<3, 3>().setIdentity();
  // d(q * (1, w/2))/dw_k = (1/2) q * (0, e_k): vector part (q_w e_k + q_v x e_k) / 2,
  // scalar part -q_v . e_k / 2.
  const Eigen::Vector3d qv(x[3], x[4], x[5]);
  const double qw = x[6];
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    const Eigen::Vector3d vec = 0.5 * (qw * e + qv.cross(e));
    j(3, 3 + k) = vec.x();
    j(4, 3 + k) = vec.y();
    j(5, 3 + k) = vec.z();
    j(6, 3 + k) = -0.5 * qv[k];
  }
}

TangentCost::TangentCost(ceres::CostFunction* inner, std::vector<bool> is_pose)
    : inner_(inner), is_pose_(std::move(is_pose)) {
  set_num_residuals(inner_->num_residuals());
  *mutable_parameter_block_sizes() = inner_->parameter_block_sizes();
}

bool TangentCost::Evaluate(double const* const* parameters, double* residuals,
                           double** jacobians) const {
  if (jacobians == nullptr) return inner_->Evaluate(parameters, residuals, nullptr);
  const int m = num_residuals();
  const size_t n = is_pose_.size();
  std::vector<std::vector<double>> ambient(n);
  std::vector<double*> ptrs(n, nullptr);
  for (size_t i = 0; i < n; ++i) {
    if (jacobians[i] == nullptr) continue;
    if (is_pose_[i]) {
      ambient[i].assign(static_cast<size_t>(m) * static_cast<size_t>(parameter_block_sizes()[i]),
                        0.0);
      ptrs[i] = ambient[i].data();
    } else {
      ptrs[i] = jacobians[i];
    }
  }
  if (!inner_->Evaluate(parameters, residuals, ptrs.data())) return false;
  for (size_t i = 0; i < n; ++i) {
    if (jacobians[i] == nullptr || !is_pose_[i]) continue;
    const int size = parameter_block_sizes()[i];  // 7: a pose; 9: a frame (pose, exposure)
    double p[kPoseSize * kPoseTangent];
    TruePlusJacobian(parameters[i], p);
    using Rows = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    const Eigen::Map<const Rows> a(ambient[i].data(), m, size);
    const Eigen::Map<const Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> pj(p);
    Eigen::Map<Rows> out(jacobians[i], m, size);
    out.leftCols<6>() = a.leftCols<7>() * pj;
    out.col(6).setZero();
    if (size > kPoseSize) out.rightCols(size - kPoseSize) = a.rightCols(size - kPoseSize);
  }
  return true;
}

}  // namespace devo
