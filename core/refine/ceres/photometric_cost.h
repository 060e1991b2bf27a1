// The photometric residual of one point of a host keyframe seen in one target frame, its 8
// pattern pixels in one residual block, with analytic Jacobians (DSO's scheme):
//   r_i = I_t(pi(R_th ray_i / rho + t_th)) - exp(la_t - la_h) (I_h,i - b_h) - b_t
// Every pattern pixel is projected exactly; the geometric Jacobian d(pixel)/d(poses, rho) is
// computed once at the point's centre and shared by the 8 pixels, each multiplying it by its
// own image gradient (DSO: "the geometric Jacobian computed once per point"). Parameter
// blocks: the host frame (pose and (la, b), 9), the target frame (9), rho; frame Jacobians
// in the layout of pose_block.h (tangent columns 0-5 and 7-8).
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <array>

#include <opencv2/core/mat.hpp>

#include "core/geometry/pinhole_camera.h"

namespace devo {

class PhotometricCost final : public ceres::SizedCostFunction<8, 9, 9, 1> {
 public:
  /// `target` is a pyramid level's CV_32FC3 (grey, d/du, d/dv) and `camera` its intrinsics;
  /// (u, v) the host pixel and `host_values` its pattern's grey levels at that level.
  PhotometricCost(const cv::Mat* target, const PinholeCamera& camera, double u, double v,
                  const std::array<double, 8>& host_values);

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

  /// What the residual needs of its two frame blocks: the host-to-target motion and the
  /// exposure terms. The same for every point of a host seen in a target at given states.
  struct Relative {
    Eigen::Matrix3d r_th;  ///< R_t^T R_h
    Eigen::Vector3d t_th;  ///< R_t^T (t_h - t_t)
    Eigen::Matrix3d rt_t;  ///< R_t^T
    double ratio;          ///< exp(la_t - la_h)
    double b_h, b_t;
  };
  static Relative RelativeOf(const double* host_block, const double* target_block);

  /// The 8 residuals at inverse depth `rho` and the frames' `relative` (no Jacobians: a
  /// cost evaluated over many points at one pair of states computes `relative` once); false
  /// and zeros where the point is not seen. The same values as Evaluate.
  bool Residuals(const Relative& relative, double rho, double* residuals) const;

  /// The target's (grey, d/du, d/dv) at the 8 pattern pixels; `seen` false where the point is
  /// not seen at those parameters (behind the camera, outside the image: all zeros then).
  struct Samples {
    std::array<std::array<float, 3>, 8> values;
    bool seen = false;
  };
  /// Evaluate, with the image samples in `samples`: where `reuse`, they are the ones taken at
  /// these same parameters before (no image access: the Jacobian evaluation at a point whose
  /// residuals were just evaluated), else they are taken and stored there. Bit-identical to
  /// Evaluate either way.
  bool EvaluateWithSamples(double const* const* parameters, double* residuals, double** jacobians,
                           Samples* samples, bool reuse) const;
  /// The same with the frames' `relative` given (RelativeOf the two frame blocks) and the
  /// point's inverse depth `rho`.
  bool EvaluateWithSamples(const Relative& relative, double rho, double* residuals,
                           double** jacobians, Samples* samples, bool reuse) const;

 private:
  // The 8 pattern pixels' samples of the target at the centre x_t (false: not seen).
  bool Sample(const Eigen::Matrix3d& r_th, const Eigen::Vector3d& xt, double rho, double inv_rho,
              std::array<std::array<float, 3>, 8>* out) const;

  const cv::Mat* target_;
  double fx_, fy_, cx_, cy_;
  double u_, v_;
  std::array<double, 8> host_;
};

}  // namespace devo
