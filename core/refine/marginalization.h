// Marginalisation of a linearised least-squares problem (solver-free): the Gaussian prior
// that variables leaving the window leave on those that stay. With the Gauss-Newton system
// H = J^T J, g = J^T r of all residuals that touch the leaving variables, the Schur complement
//   H* = H_kk - H_km H_mm^-1 H_mk,   g* = g_k - H_km H_mm^-1 g_m
// is the information that remains; it is stored as a linear residual r(d) = r0 + J d with
// J^T J = H* and J^T r0 = g* (VINS-Mono's factorisation, by the eigen-decomposition of H*).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

namespace devo {

/// Tangent dimensions a keyframe carries in the prior: pose (6: translation, rotation) and
/// affine exposure (log a, b).
constexpr int kFrameStateDim = 8;

/// A marginalisation prior on keyframes: r(x) = r0 + J (x [-] x0), x0 the linearisation point
/// (pose block [t, q] and [log a, b] of each keyframe), [-] the pose manifold's Minus.
struct MarginalPrior {
  std::vector<size_t> frames;             ///< keyframe frame indices, in J's column order
  std::vector<std::array<double, 9>> x0;  ///< per frame: tx ty tz qx qy qz qw log_a b
  Eigen::MatrixXd jacobian;               ///< rows x (8 per frame)
  Eigen::VectorXd r0;
  bool empty() const { return frames.empty(); }
};

/// The Schur complement of the first `m` variables of (H, g), factorised into (J, r0).
/// Eigenvalues below `eps` x the largest are dropped (directions without information).
void MarginalizeLinear(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& g, int m,
                       Eigen::MatrixXd* jacobian, Eigen::VectorXd* r0, double eps = 1e-10);

/// The same Schur complement where the leaving variables [d, m) are coupled to no other
/// leaving variable (H_mm is diagonal there: a point's inverse depth touches frames only).
/// They are eliminated first, each by its scalar (zero ones skipped), and only the first d
/// go through the eigen-decomposition: O(m) instead of O(m^3) for a keyframe's points.
void MarginalizeLinear(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& g, int m, int d,
                       Eigen::MatrixXd* jacobian, Eigen::VectorXd* r0, double eps = 1e-10);

}  // namespace devo
