#include "core/refine/ceres/marginal_prior_cost.h"

#include "core/refine/ceres/pose_block.h"

namespace devo {

MarginalPriorCost::MarginalPriorCost(const MarginalPrior& prior) : prior_(prior) {
  set_num_residuals(static_cast<int>(prior_.jacobian.rows()));
  for (size_t i = 0; i < prior_.frames.size(); ++i) {
    mutable_parameter_block_sizes()->push_back(kFrameSize);
  }
}

bool MarginalPriorCost::Evaluate(double const* const* parameters, double* residuals,
                                 double** jacobians) const {
  const size_t n = prior_.frames.size();
  Eigen::VectorXd d(static_cast<Eigen::Index>(kFrameStateDim * n));
  const FrameManifold manifold;
  for (size_t i = 0; i < n; ++i) {
    manifold.Minus(parameters[i], prior_.x0[i].data(), d.data() + kFrameStateDim * i);  // x [-] x0
  }
  const Eigen::Index rows = prior_.jacobian.rows();
  Eigen::Map<Eigen::VectorXd>(residuals, rows) = prior_.r0 + prior_.jacobian * d;
  if (jacobians == nullptr) return true;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Index c = static_cast<Eigen::Index>(kFrameStateDim * i);
    if (jacobians[i] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kFrameSize, Eigen::RowMajor>> j(
          jacobians[i], rows, kFrameSize);
      j.leftCols<6>() = prior_.jacobian.middleCols(c, 6);
      j.col(6).setZero();
      j.rightCols<2>() = prior_.jacobian.middleCols(c + 6, 2);
    }
  }
  return true;
}

}  // namespace devo
