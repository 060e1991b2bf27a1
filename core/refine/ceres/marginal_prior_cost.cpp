#include "core/refine/ceres/marginal_prior_cost.h"

#include "core/refine/ceres/pose_block.h"

namespace devo {

MarginalPriorCost::MarginalPriorCost(const MarginalPrior& prior) : prior_(prior) {
  set_num_residuals(static_cast<int>(prior_.jacobian.rows()));
  for (size_t i = 0; i < prior_.frames.size(); ++i) {
    mutable_parameter_block_sizes()->push_back(kPoseSize);
    mutable_parameter_block_sizes()->push_back(2);
  }
}

void MarginalPriorCost::Delta(const double* pose, const double* ab, const std::array<double, 9>& x0,
                              double* out) {
  PoseManifold().Minus(pose, x0.data(), out);
  out[6] = ab[0] - x0[7];
  out[7] = ab[1] - x0[8];
}

bool MarginalPriorCost::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  const size_t n = prior_.frames.size();
  Eigen::VectorXd d(static_cast<Eigen::Index>(kFrameStateDim * n));
  for (size_t i = 0; i < n; ++i) {
    Delta(parameters[2 * i], parameters[2 * i + 1], prior_.x0[i], d.data() + kFrameStateDim * i);
  }
  const Eigen::Index rows = prior_.jacobian.rows();
  Eigen::Map<Eigen::VectorXd>(residuals, rows) = prior_.r0 + prior_.jacobian * d;
  if (jacobians == nullptr) return true;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Index c = static_cast<Eigen::Index>(kFrameStateDim * i);
    if (jacobians[2 * i] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>> j(jacobians[2 * i],
                                                                              rows, 7);
      j.leftCols<6>() = prior_.jacobian.middleCols(c, 6);
      j.col(6).setZero();
    }
    if (jacobians[2 * i + 1] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>> j(jacobians[2 * i + 1],
                                                                              rows, 2);
      j = prior_.jacobian.middleCols(c + 6, 2);
    }
  }
  return true;
}

}  // namespace devo
