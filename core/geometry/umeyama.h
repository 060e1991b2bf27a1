// Least-squares similarity alignment of two point sets (Umeyama, PAMI 1991), as evo computes
// it: `to_i ~ scale * R * from_i + t`.
#pragma once

#include <Eigen/Core>

namespace devo {

/// A similarity transform p -> scale * rotation * p + translation.
struct Sim3 {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const {
    return scale * (rotation * p) + translation;
  }
};

/// Umeyama alignment of `from` onto `to` (3 x n each, column i paired with column i):
/// cross-covariance sum (to - mean_to)(from - mean_from)^T / n, SVD U D V^T,
/// S = diag(1, 1, -1) when det(U) det(V) < 0, R = U S V^T,
/// scale = trace(D S) / sigma_from^2 when `with_scale` (1 otherwise), t = mean_to - scale R
/// mean_from. Throws DataError for fewer than 3 pairs or a degenerate (collinear or coincident)
/// set.
Sim3 AlignUmeyama(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to, bool with_scale);

/// Scale-only alignment: s = sum from.to / sum from.from (no rotation or translation).
/// Throws DataError when every `from` point is at the origin.
Sim3 AlignScaleOnly(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to);

}  // namespace devo
