// Marginalisation against the batch solution on a linear-Gaussian problem: a chain of 2-D
// states with a prior on the first, odometry between neighbours and skip links over two.
// Solved in a sliding window of three states, each leaving state marginalised into a prior
// (MarginalizeLinear), the last window's estimate equals the batch least-squares solution of
// all residuals at once (exactly, up to round-off: marginalisation is exact for linear
// Gaussian problems). Dropping the leaving states' residuals instead does not.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
#include <vector>

#include "core/refine/marginalization.h"

namespace devo {
namespace {

constexpr int kD = 2;  // state dimension
constexpr int kStates = 12;
constexpr int kWindow = 3;

// A whitened linear residual r = A_1 x_i + A_2 x_j - z over states i and j (j may equal -1).
struct Factor {
  int i, j;
  Eigen::Matrix2d ai, aj;
  Eigen::Vector2d z;
};

std::vector<Factor> MakeFactors(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0, 1);
  auto rnd = [&] {
    Eigen::Matrix2d m;
    m << 1 + 0.3 * n01(rng), 0.3 * n01(rng), 0.3 * n01(rng), 1 + 0.3 * n01(rng);
    return m;
  };
  std::vector<Factor> f;
  f.push_back({0, -1, rnd(), Eigen::Matrix2d::Zero(), Eigen::Vector2d(n01(rng), n01(rng))});
  for (int k = 0; k + 1 < kStates; ++k) {
    f.push_back({k, k + 1, -rnd(), rnd(), Eigen::Vector2d(1 + n01(rng), n01(rng))});
    if (k + 2 < kStates) f.push_back({k, k + 2, -rnd(), rnd(), Eigen::Vector2d(2 + n01(rng), 0)});
  }
  return f;
}

// Least squares over the states `ids` (others absent), with an optional linear prior
// r0 + jac (x_prior_ids - x0) on the first states of `ids`.
Eigen::VectorXd Solve(const std::vector<Factor>& factors, const std::vector<int>& ids,
                      const Eigen::MatrixXd& jac, const Eigen::VectorXd& r0,
                      const Eigen::VectorXd& x0) {
  const int n = kD * static_cast<int>(ids.size());
  auto col = [&](int s) {
    for (size_t k = 0; k < ids.size(); ++k)
      if (ids[k] == s) return kD * static_cast<int>(k);
    return -1;
  };
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);  // at x = 0
  for (const auto& f : factors) {
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(kD, n);
    a.middleCols(col(f.i), kD) = f.ai;
    if (f.j >= 0) a.middleCols(col(f.j), kD) = f.aj;
    hessian += a.transpose() * a;
    g += a.transpose() * (-f.z);
  }
  if (jac.size() > 0) {
    const int p = static_cast<int>(jac.cols());
    hessian.topLeftCorner(p, p) += jac.transpose() * jac;
    g.head(p) += jac.transpose() * (r0 - jac * x0);
  }
  return hessian.ldlt().solve(-g);
}

TEST(Marginalization, SlidingWindowEqualsTheBatchSolution) {
  const auto factors = MakeFactors(7);
  std::vector<int> all(kStates);
  for (int k = 0; k < kStates; ++k) all[static_cast<size_t>(k)] = k;
  const Eigen::VectorXd batch = Solve(factors, all, {}, {}, {});

  for (const bool marginalise : {true, false}) {
    Eigen::MatrixXd jac;
    Eigen::VectorXd r0, x0;
    std::vector<int> window;
    Eigen::VectorXd x;
    for (int s = 0; s < kStates; ++s) {
      window.push_back(s);
      // The factors whose states are all in the window and not yet folded into the prior.
      std::vector<Factor> active;
      for (const auto& f : factors) {
        const bool in = f.i >= window.front() && f.j <= s && (f.j < 0 || f.j >= window.front());
        if (in && f.i <= s) active.push_back(f);
      }
      x = Solve(active, window, jac, r0, x0);
      if (static_cast<int>(window.size()) < kWindow || s == kStates - 1) continue;
      // Marginalise window.front(): its factors and the prior, linearised at x (exact here).
      const int leaving = window.front();
      const int n = kD * static_cast<int>(window.size());
      Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(n, n);
      Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
      for (const auto& f : active) {
        if (f.i != leaving) continue;
        Eigen::MatrixXd a = Eigen::MatrixXd::Zero(kD, n);
        a.middleCols(static_cast<Eigen::Index>(kD) * (f.i - leaving), kD) = f.ai;
        if (f.j >= 0) a.middleCols(static_cast<Eigen::Index>(kD) * (f.j - leaving), kD) = f.aj;
        const Eigen::VectorXd r = a * x - f.z;
        hessian += a.transpose() * a;
        g += a.transpose() * r;
      }
      if (jac.size() > 0) {
        const int p = static_cast<int>(jac.cols());
        const Eigen::VectorXd r = r0 + jac * (x.head(p) - x0);
        hessian.topLeftCorner(p, p) += jac.transpose() * jac;
        g.head(p) += jac.transpose() * r;
      }
      window.erase(window.begin());
      x0 = x.tail(n - kD);
      if (marginalise) {
        MarginalizeLinear(hessian, g, kD, &jac, &r0);
      } else {
        jac.resize(0, 0);  // the leaving state's information dropped
        r0.resize(0);
      }
    }
    const Eigen::VectorXd expected = batch.tail(kD * static_cast<Eigen::Index>(window.size()));
    const double err = (x - expected).cwiseAbs().maxCoeff();
    if (marginalise) {
      EXPECT_LT(err, 1e-9) << "window " << x.transpose() << "\nbatch  " << expected.transpose();
    } else {
      EXPECT_GT(err, 1e-3) << "dropping the information should change the estimate";
    }
  }
}

TEST(Marginalization, DiagonalPointsGiveTheDenseSchurComplement) {
  // A window's shape: one leaving frame (8), its 40 points (diagonal among themselves, each
  // coupled to the leaving frame and to some of 3 staying frames), 24 staying variables; one
  // point without any residual (a zero row and column). The structured elimination must give
  // the dense one's information H* = J^T J and gradient g* = J^T r0.
  const int frame = 8, points = 40, stay = 24, n = frame + points + stay;
  std::mt19937 rng(3);
  std::normal_distribution<double> e(0, 1);
  Eigen::MatrixXd hessian = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
  for (int p = 0; p < points; ++p) {
    if (p == 7) continue;  // seen by nothing
    for (int target = 0; target < 3; ++target) {
      if ((p + target) % 4 == 0) continue;
      // An 8-row residual on (leaving frame, the point, one staying frame).
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(8, n);
      for (int r = 0; r < 8; ++r) {
        for (int c = 0; c < frame; ++c) a(r, c) = e(rng);
        a(r, frame + p) = e(rng);
        for (int c = 0; c < 8; ++c) a(r, frame + points + 8 * target + c) = e(rng);
      }
      Eigen::VectorXd r(8);
      for (int i = 0; i < 8; ++i) r[i] = e(rng);
      hessian += a.transpose() * a;
      g += a.transpose() * r;
    }
    if (p != 7) hessian(frame + p, frame + p) += 0.5;  // the point's prior
  }
  Eigen::MatrixXd jd, js;
  Eigen::VectorXd rd, rs;
  MarginalizeLinear(hessian, g, frame + points, &jd, &rd);
  MarginalizeLinear(hessian, g, frame + points, frame, &js, &rs);
  const Eigen::MatrixXd hd = jd.transpose() * jd, hs = js.transpose() * js;
  ASSERT_EQ(hs.rows(), stay);
  EXPECT_LT((hd - hs).cwiseAbs().maxCoeff(), 1e-9 * hd.cwiseAbs().maxCoeff());
  const Eigen::VectorXd gd = jd.transpose() * rd, gs = js.transpose() * rs;
  EXPECT_LT((gd - gs).cwiseAbs().maxCoeff(), 1e-9 * gd.cwiseAbs().maxCoeff());
  // Coupled "diagonal" variables are a programming error, not a silent wrong answer.
  hessian(frame + 1, frame + 2) = hessian(frame + 2, frame + 1) = 0.1;
  EXPECT_THROW(MarginalizeLinear(hessian, g, frame + points, frame, &js, &rs), std::exception);
}

TEST(Marginalization, SchurComplementOfAKnownSystem) {
  // hessian = [[4, 2], [2, 3]], g = [2, 1]: hessian* = 3 - 2 * 2 / 4 = 2, g* = 1 - 2 * 2 / 4 = 0.
  Eigen::MatrixXd hessian(2, 2);
  hessian << 4, 2, 2, 3;
  Eigen::VectorXd g(2);
  g << 2, 1;
  Eigen::MatrixXd jac;
  Eigen::VectorXd r0;
  MarginalizeLinear(hessian, g, 1, &jac, &r0);
  ASSERT_EQ(jac.rows(), 1);
  EXPECT_NEAR((jac.transpose() * jac)(0, 0), 2.0, 1e-12);
  EXPECT_NEAR((jac.transpose() * r0)(0), 0.0, 1e-12);
  g << 2, 3;  // g* = 3 - 1 = 2
  MarginalizeLinear(hessian, g, 1, &jac, &r0);
  EXPECT_NEAR((jac.transpose() * r0)(0), 2.0, 1e-12);
}

}  // namespace
}  // namespace devo
