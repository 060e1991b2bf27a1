#include "core/geometry/umeyama.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <string>

#include "core/common/error.h"

namespace devo {

Sim3 AlignUmeyama(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to, bool with_scale) {
  DEVO_CHECK(from.cols() == to.cols(), "point sets must have the same size");
  const Eigen::Index n = from.cols();
  if (n < 3) {
    throw DataError("alignment needs at least 3 matched positions, got " + std::to_string(n));
  }
  const Eigen::Vector3d mean_from = from.rowwise().mean();
  const Eigen::Vector3d mean_to = to.rowwise().mean();
  const Eigen::Matrix3Xd from_c = from.colwise() - mean_from;
  const Eigen::Matrix3Xd to_c = to.colwise() - mean_to;
  const double sigma_from = from_c.squaredNorm() / static_cast<double>(n);
  const Eigen::Matrix3d cov = to_c * from_c.transpose() / static_cast<double>(n);

  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d& d = svd.singularValues();
  // Rank below 2 (coincident or collinear positions) leaves the rotation undetermined.
  if (!(sigma_from > 0.0) || !(d(0) > 0.0) || d(1) <= 1e-10 * d(0)) {
    throw DataError(
        "degenerate alignment: the positions are coincident or collinear, so the rotation is "
        "undetermined (use --align none or scale)");
  }
  Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) s(2, 2) = -1.0;

  Sim3 out;
  out.rotation = svd.matrixU() * s * svd.matrixV().transpose();
  out.scale = with_scale ? (d.asDiagonal() * s).trace() / sigma_from : 1.0;
  out.translation = mean_to - out.scale * out.rotation * mean_from;
  return out;
}

Sim3 AlignScaleOnly(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to) {
  DEVO_CHECK(from.cols() == to.cols(), "point sets must have the same size");
  const double denom = from.squaredNorm();
  if (!(denom > 0.0)) {
    throw DataError("degenerate scale alignment: every estimated position is at the origin");
  }
  Sim3 out;
  out.scale = (from.array() * to.array()).sum() / denom;
  if (!(out.scale > 0.0)) {
    throw DataError("degenerate scale alignment: the best scale is not positive");
  }
  return out;
}

}  // namespace devo
