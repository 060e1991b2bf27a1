#include "core/refine/marginalization.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "core/common/error.h"

namespace devo {

void MarginalizeLinear(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& g, int m,
                       Eigen::MatrixXd* jacobian, Eigen::VectorXd* r0, double eps) {
  const int n = static_cast<int>(hessian.rows());
  DEVO_CHECK(hessian.cols() == n && g.size() == n && m >= 0 && m <= n, "marginalisation sizes");
  const int k = n - m;
  Eigen::MatrixXd hs = hessian.bottomRightCorner(k, k);
  Eigen::VectorXd gs = g.tail(k);
  if (m > 0) {
    // H_mm may be singular along directions no residual constrains: invert on its range.
    const Eigen::MatrixXd hmm =
        0.5 * (hessian.topLeftCorner(m, m) + hessian.topLeftCorner(m, m).transpose());
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(hmm);
    const double top = std::max(es.eigenvalues().maxCoeff(), 0.0);
    Eigen::VectorXd inv = es.eigenvalues();
    for (int i = 0; i < m; ++i) inv[i] = inv[i] > eps * top && inv[i] > 0 ? 1.0 / inv[i] : 0.0;
    const Eigen::MatrixXd hmm_inv =
        es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
    const Eigen::MatrixXd hkm = hessian.bottomLeftCorner(k, m);
    hs -= hkm * hmm_inv * hkm.transpose();
    gs -= hkm * hmm_inv * g.head(m);
  }
  hs = 0.5 * (hs + hs.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(hs);
  const double top = std::max(es.eigenvalues().maxCoeff(), 0.0);
  Eigen::VectorXd s = es.eigenvalues(), s_inv = es.eigenvalues();
  for (int i = 0; i < k; ++i) {
    const bool keep = s[i] > eps * top && s[i] > 0;
    s[i] = keep ? std::sqrt(s[i]) : 0.0;
    s_inv[i] = keep ? 1.0 / s[i] : 0.0;
  }
  *jacobian = s.asDiagonal() * es.eigenvectors().transpose();
  *r0 = s_inv.asDiagonal() * es.eigenvectors().transpose() * gs;
}

}  // namespace devo
