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

void MarginalizeLinear(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& g, int m, int d,
                       Eigen::MatrixXd* jacobian, Eigen::VectorXd* r0, double eps) {
  const int n = static_cast<int>(hessian.rows());
  DEVO_CHECK(hessian.cols() == n && g.size() == n && d >= 0 && d <= m && m <= n,
             "marginalisation sizes");
  const int np = m - d;  // the diagonal block's variables
  const int nr = n - np;
  // The others, [0, d) and [m, n), in that order: other index i is variable Other(i).
  const auto other = [&](int i) { return i < d ? i : i + np; };
  Eigen::MatrixXd hr(nr, nr), hrp(nr, np);
  Eigen::VectorXd gr(nr);
  for (int i = 0; i < nr; ++i) {
    gr[i] = g[other(i)];
    for (int j = 0; j < nr; ++j) hr(i, j) = hessian(other(i), other(j));
    for (int j = 0; j < np; ++j) hrp(i, j) = hessian(other(i), d + j);
  }
  const Eigen::VectorXd diag = hessian.diagonal().segment(d, np);
  const double top = np > 0 ? std::max(diag.maxCoeff(), 0.0) : 0.0;
  Eigen::VectorXd inv(np);
  for (int j = 0; j < np; ++j) {
    for (int k = j + 1; k < np; ++k) {
      DEVO_CHECK(hessian(d + j, d + k) == 0.0 && hessian(d + k, d + j) == 0.0,
                 "marginalisation: the variables taken as diagonal are coupled");
    }
    inv[j] = diag[j] > eps * top && diag[j] > 0 ? 1.0 / diag[j] : 0.0;
  }
  hr -= hrp * inv.asDiagonal() * hrp.transpose();
  gr -= hrp * inv.cwiseProduct(g.segment(d, np));
  MarginalizeLinear(hr, gr, d, jacobian, r0, eps);
}

}  // namespace devo
