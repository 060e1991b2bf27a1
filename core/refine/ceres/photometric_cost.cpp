#include "core/refine/ceres/photometric_cost.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/refine/ceres/pose_block.h"
#include "core/refine/keyframe_data.h"

namespace devo {

PhotometricCost::PhotometricCost(const cv::Mat* target, const PinholeCamera& camera, double u,
                                 double v, const std::array<double, 8>& host_values)
    : target_(target),
      fx_(camera.fx),
      fy_(camera.fy),
      cx_(camera.cx),
      cy_(camera.cy),
      u_(u),
      v_(v),
      host_(host_values) {}

PhotometricCost::Relative PhotometricCost::RelativeOf(const double* ph, const double* pt) {
  const Eigen::Quaterniond qh(ph[6], ph[3], ph[4], ph[5]), qt(pt[6], pt[3], pt[4], pt[5]);
  const Eigen::Matrix3d rh = qh.normalized().toRotationMatrix();
  Relative out;
  out.rt_t = qt.normalized().toRotationMatrix().transpose();
  const Eigen::Vector3d th(ph[0], ph[1], ph[2]), tt(pt[0], pt[1], pt[2]);
  out.r_th = out.rt_t * rh;
  out.t_th = out.rt_t * (th - tt);
  // (log a, b) follow the pose in a frame block.
  out.ratio = std::exp(pt[kPoseSize] - ph[kPoseSize]);
  out.b_h = ph[kPoseSize + 1];
  out.b_t = pt[kPoseSize + 1];
  return out;
}

bool PhotometricCost::Residuals(const Relative& rel, double rho, double* residuals) const {
  Samples samples;
  EvaluateWithSamples(rel, rho, residuals, nullptr, &samples, false);
  return samples.seen;
}

bool PhotometricCost::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  Samples samples;
  return EvaluateWithSamples(parameters, residuals, jacobians, &samples, false);
}

bool PhotometricCost::EvaluateWithSamples(double const* const* parameters, double* residuals,
                                          double** jacobians, Samples* samples, bool reuse) const {
  return EvaluateWithSamples(RelativeOf(parameters[0], parameters[1]), parameters[2][0], residuals,
                             jacobians, samples, reuse);
}

bool PhotometricCost::EvaluateWithSamples(const Relative& rel, double rho, double* residuals,
                                          double** jacobians, Samples* samples, bool reuse) const {
  const Eigen::Matrix3d& r_th = rel.r_th;
  const Eigen::Matrix3d& rt_t = rel.rt_t;
  const double ratio = rel.ratio;
  const Eigen::Vector3d ray0((u_ - cx_) / fx_, (v_ - cy_) / fy_, 1.0);
  const double inv_rho = 1.0 / rho;
  const Eigen::Vector3d xh = ray0 * inv_rho;  // the centre in host coordinates
  const Eigen::Vector3d xt = r_th * xh + rel.t_th;
  if (!reuse) samples->seen = Sample(r_th, xt, rho, inv_rho, &samples->values);
  if (!samples->seen) {
    for (int i = 0; i < 8; ++i) residuals[i] = 0;
    if (jacobians == nullptr) return true;
    const std::ptrdiff_t sizes[3] = {kFrameSize, kFrameSize, 1};
    for (int b = 0; b < 3; ++b) {
      if (jacobians[b] != nullptr) std::fill(jacobians[b], jacobians[b] + 8 * sizes[b], 0.0);
    }
    return true;
  }
  const auto& sample = samples->values;
  for (size_t i = 0; i < kPattern.size(); ++i) {
    residuals[i] = sample[i][0] - ratio * (host_[i] - rel.b_h) - rel.b_t;
  }
  if (jacobians == nullptr) return true;

  // d(pixel)/d(x_t) at the centre.
  const double iz = 1.0 / xt.z();
  Eigen::Matrix<double, 2, 3> dpix;
  dpix << fx_ * iz, 0, -fx_ * xt.x() * iz * iz, 0, fy_ * iz, -fy_ * xt.y() * iz * iz;
  // d(x_t)/d(delta_host) = [R_t^T, -R_th [x_h]x]; d(x_t)/d(delta_target) = [-R_t^T, [x_t]x];
  // d(x_t)/d(rho) = -R_th ray0 / rho^2.
  Eigen::Matrix<double, 2, 6> g_host, g_target;
  g_host.leftCols<3>() = dpix * rt_t;
  g_host.rightCols<3>() = -dpix * r_th * Hat(xh);
  g_target.leftCols<3>() = -dpix * rt_t;
  g_target.rightCols<3>() = dpix * Hat(xt);
  const Eigen::Vector2d g_rho = -dpix * r_th * ray0 / (rho * rho);
  using FrameJacobian = Eigen::Matrix<double, 8, kFrameSize, Eigen::RowMajor>;
  for (std::ptrdiff_t i = 0; i < 8; ++i) {
    const auto& si = sample[static_cast<size_t>(i)];
    const Eigen::RowVector2d grad(si[1], si[2]);
    const double hv = ratio * (host_[static_cast<size_t>(i)] - rel.b_h);
    if (jacobians[0] != nullptr) {  // host: pose, (la, b)
      Eigen::Map<FrameJacobian> j(jacobians[0]);
      j.row(i).head<6>() = grad * g_host;
      j(i, 6) = 0;
      j(i, 7) = hv;
      j(i, 8) = ratio;
    }
    if (jacobians[1] != nullptr) {  // target: pose, (la, b)
      Eigen::Map<FrameJacobian> j(jacobians[1]);
      j.row(i).head<6>() = grad * g_target;
      j(i, 6) = 0;
      j(i, 7) = -hv;
      j(i, 8) = -1.0;
    }
    if (jacobians[2] != nullptr) jacobians[2][i] = grad * g_rho;
  }
  return true;
}

bool PhotometricCost::Sample(const Eigen::Matrix3d& r_th, const Eigen::Vector3d& xt, double rho,
                             double inv_rho, std::array<std::array<float, 3>, 8>* out) const {
  if (!(rho > 0) || !std::isfinite(rho) || xt.z() < 1e-2) return false;
  // A pattern pixel (du, dv) off the centre is at x_t + (du R_th e_u / fx + dv R_th e_v / fy) /
  // rho in the target: the same exact projection as from its own ray, with one division.
  const Eigen::Vector3d step_u = r_th.col(0) * (inv_rho / fx_);
  const Eigen::Vector3d step_v = r_th.col(1) * (inv_rho / fy_);
  const int w = target_->cols, h = target_->rows;
  for (size_t i = 0; i < kPattern.size(); ++i) {
    const Eigen::Vector3d x = xt + kPattern[i][0] * step_u + kPattern[i][1] * step_v;
    if (x.z() < 1e-2) return false;
    const double iz = 1.0 / x.z();
    const double pu = fx_ * x.x() * iz + cx_, pv = fy_ * x.y() * iz + cy_;
    if (!(pu >= 1 && pv >= 1 && pu <= w - 2 && pv <= h - 2) ||
        !SampleBilinear3(*target_, pu, pv, (*out)[i].data())) {
      return false;
    }
  }
  return true;
}

}  // namespace devo
