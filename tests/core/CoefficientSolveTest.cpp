// The one coefficient solve (model/CoefficientSolve.h) and the one scalar lobe
// product (model/LobeProduct.h), each against an independent computation.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>

#include "ModelTestUtil.h"
#include "lobe/model/CoefficientSolve.h"
#include "lobe/model/LobeProduct.h"
#include "lobe/model/ModelConstants.h"
#include "lobe/model/SrbfReference.h"

namespace lobe {
namespace {

Eigen::MatrixXd randomMatrix(int rows, int cols, std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Eigen::MatrixXd m(rows, cols);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) m(i, j) = g(rng);
  return m;
}

// Inside the box the solve is the weighted least-squares solution, found here by
// a QR factorisation of the sqrt(w)-scaled design instead of normal equations.
TEST(CoefficientSolve, UnboundedIsTheWeightedLeastSquaresSolution) {
  std::mt19937_64 rng(3);
  const int K = 200, J = 6;
  const Eigen::MatrixXd G = randomMatrix(K, J, rng), T = randomMatrix(K, 3, rng);
  Eigen::VectorXd w(K);
  std::uniform_real_distribution<double> u(0.1, 2.0);
  for (int k = 0; k < K; ++k) w[k] = u(rng);
  const model::CoefficientSystem s = model::coefficientSystem(G, w, T);
  const Eigen::MatrixXd mu = model::solveCoefficients(s.A, s.B, 0.0);
  const Eigen::VectorXd sw = w.cwiseSqrt();
  const Eigen::MatrixXd qr = (sw.asDiagonal() * G).colPivHouseholderQr().solve(sw.asDiagonal() * T);
  EXPECT_LT((mu - qr).cwiseAbs().maxCoeff(), 1e-10 * qr.cwiseAbs().maxCoeff());
  // Without weights the system is G^T G, G^T T.
  const model::CoefficientSystem plain = model::coefficientSystem(G, Eigen::VectorXd(), T);
  EXPECT_LT((plain.A - G.transpose() * G).cwiseAbs().maxCoeff(), 1e-12 * K);
  EXPECT_LT((plain.B - G.transpose() * T).cwiseAbs().maxCoeff(), 1e-12 * K);
}

// Outside the box: every channel satisfies the optimality conditions of the
// box-constrained quadratic (projected gradient zero: g_j = 0 where free, g_j
// pointing outwards where mu_j sits on a bound), and it beats a dense grid of
// feasible points on a 2-lobe case.
TEST(CoefficientSolve, BoundedMeetsTheKktConditions) {
  std::mt19937_64 rng(11);
  const int K = 300, J = 5;
  Eigen::MatrixXd G = randomMatrix(K, J, rng);
  G.col(1) = G.col(0) + 0.05 * G.col(1);  // nearly collinear: a large cancelling solution
  const Eigen::MatrixXd T = 3.0 * randomMatrix(K, 3, rng);
  const model::CoefficientSystem s = model::coefficientSystem(G, Eigen::VectorXd(), T);
  const double bound = 0.5;
  const Eigen::MatrixXd free = model::solveCoefficients(s.A, s.B, 0.0);
  ASSERT_GT(free.cwiseAbs().maxCoeff(), bound) << "the case must leave the box";
  const Eigen::MatrixXd mu = model::solveCoefficients(s.A, s.B, 0.0, bound);
  const double scale = s.A.diagonal().maxCoeff() * bound;
  int onBound = 0;
  for (int c = 0; c < 3; ++c) {
    const Eigen::VectorXd g = s.A * mu.col(c) - s.B.col(c);
    for (int j = 0; j < J; ++j) {
      ASSERT_LE(std::abs(mu(j, c)), bound + 1e-12);
      onBound += std::abs(mu(j, c)) >= bound - 1e-9;
      if (mu(j, c) >= bound - 1e-9)
        EXPECT_LE(g[j], 1e-6 * scale) << "c " << c << " j " << j;
      else if (mu(j, c) <= -bound + 1e-9)
        EXPECT_GE(g[j], -1e-6 * scale) << "c " << c << " j " << j;
      else
        EXPECT_NEAR(g[j], 0.0, 1e-6 * scale) << "c " << c << " j " << j;
    }
  }
  EXPECT_GT(onBound, 0);
  // Two lobes: no point of a 201 x 201 grid over the box does better.
  const Eigen::MatrixXd G2 = G.leftCols(2);
  const model::CoefficientSystem s2 = model::coefficientSystem(G2, Eigen::VectorXd(), T);
  const Eigen::MatrixXd mu2 = model::solveCoefficients(s2.A, s2.B, 0.0, bound);
  for (int c = 0; c < 3; ++c) {
    const auto f = [&](const Eigen::Vector2d& m) {
      return m.dot(s2.A * m) - 2.0 * s2.B.col(c).dot(m);
    };
    const double best = f(mu2.col(c));
    double gridBest = 1e300;
    for (int a = -100; a <= 100; ++a)
      for (int b = -100; b <= 100; ++b)
        gridBest = std::min(gridBest, f(Eigen::Vector2d(a, b) * bound / 100.0));
    EXPECT_LE(best, gridBest + 1e-9 * std::abs(gridBest)) << "channel " << c;
  }
}

TEST(CoefficientSolve, SingularSystemsStaySolvableWithTheRidge) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(3, 3), B = Eigen::MatrixXd::Zero(3, 3);
  A.topLeftCorner(2, 2).setOnes();  // two identical lobes and a dead one
  B.row(0).setConstant(2.0);
  B.row(1).setConstant(2.0);
  const Eigen::MatrixXd mu = model::solveCoefficients(A, B, 1e-10);
  ASSERT_TRUE(mu.allFinite());
  // The pair's sum reproduces the data; the ridge splits it evenly.
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(mu(0, c) + mu(1, c), 2.0, 1e-6);
    EXPECT_NEAR(mu(0, c), mu(1, c), 1e-6);
    EXPECT_EQ(mu(2, c), 0.0);
  }
}

// lobeProducts against Eq. (1) and (4) written out with acos-free plain
// arithmetic: exp(sum_n lambda_n (psi_n . xi_n / |xi_n| - 1)), capped; and the
// reference evaluation sum_j mu_j G_j built on it.
TEST(LobeProduct, MatchesTheEquationsWrittenOut) {
  const ParameterLayout L{4, 3};
  int cappedLobes = 0;
  for (int seed = 1; seed <= 8; ++seed) {
    std::vector<double> x = testing::randomParameters(L, seed, -20.0, 20.0);
    const model::UnitCentres xi(L, x.data());
    const Eigen::Vector3d l = Eigen::Vector3d(0.3, -0.2, 0.9).normalized();
    const Eigen::Vector3d v = Eigen::Vector3d(-0.5, 0.1, 0.8).normalized();
    std::vector<Eigen::Vector3d> psi(3);
    for (int n = 0; n < 3; ++n) psi[n] = model::psi(x[L.alpha(n, 0)], x[L.alpha(n, 1)], l, v);
    std::vector<double> G(4);
    std::vector<char> capped(4);
    model::lobeProducts(L, x.data(), xi, psi.data(), G.data(), capped.data());
    Eigen::Vector3d rho = Eigen::Vector3d::Zero();
    for (int j = 0; j < 4; ++j) {
      double e = 0.0;
      for (int n = 0; n < 3; ++n) {
        const Eigen::Vector3d c(x[L.xi(j, n)], x[L.xi(j, n) + 1], x[L.xi(j, n) + 2]);
        e += x[L.lambda(j, n)] * (psi[n].dot(c) / c.norm() - 1.0);
      }
      EXPECT_EQ(bool(capped[j]), e > model::kExponentMax) << "seed " << seed << " lobe " << j;
      cappedLobes += e > model::kExponentMax;
      const double expected = std::exp(std::min(e, model::kExponentMax));
      EXPECT_NEAR(G[j], expected, 1e-12 * expected) << "seed " << seed << " lobe " << j;
      for (int c = 0; c < 3; ++c) rho[c] += x[L.mu(j, c)] * expected;
    }
    const Eigen::Vector3d ref = model::evaluate(L, x.data(), l, v);
    EXPECT_LT((ref - rho).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, rho.cwiseAbs().maxCoeff()));
  }
  EXPECT_GT(cappedLobes, 0) << "the cases must reach the exponent cap";
}

// Non-negative coefficients (editable fits): the solve of a case whose free
// solution has negative entries meets the optimality conditions of mu >= 0
// (g_j = 0 where mu_j > 0, g_j >= 0 where mu_j = 0, g = A mu - B), and no
// non-negative point of a random cloud does better.
TEST(CoefficientSolve, NonNegativeMeetsTheKktConditions) {
  std::mt19937_64 rng(5);
  const int K = 250, J = 6;
  const Eigen::MatrixXd G = randomMatrix(K, J, rng).cwiseAbs(), T = randomMatrix(K, 3, rng);
  const model::CoefficientSystem s = model::coefficientSystem(G, Eigen::VectorXd(), T);
  const double inf = std::numeric_limits<double>::infinity();
  ASSERT_LT(model::solveCoefficients(s.A, s.B, 0.0).minCoeff(), 0.0) << "must leave mu >= 0";
  const Eigen::MatrixXd mu = model::solveCoefficients(s.A, s.B, 0.0, 0.0, inf);
  ASSERT_GE(mu.minCoeff(), 0.0);
  const Eigen::MatrixXd g = s.A * mu - s.B;
  const double scale = s.B.cwiseAbs().maxCoeff();
  int active = 0;
  for (int c = 0; c < 3; ++c)
    for (int j = 0; j < J; ++j) {
      if (mu(j, c) > 1e-9) {
        EXPECT_NEAR(g(j, c), 0.0, 1e-6 * scale) << j << "," << c;
      } else {
        EXPECT_GT(g(j, c), -1e-6 * scale) << j << "," << c;
        ++active;
      }
    }
  EXPECT_GT(active, 0);
  auto objective = [&](const Eigen::VectorXd& m, int c) {
    return 0.5 * m.dot(s.A * m) - s.B.col(c).dot(m);
  };
  std::uniform_real_distribution<double> step(-0.2, 0.2);
  for (int c = 0; c < 3; ++c)
    for (int trial = 0; trial < 2000; ++trial) {
      Eigen::VectorXd m = mu.col(c);
      for (int j = 0; j < J; ++j) m[j] = std::max(0.0, m[j] + step(rng));
      EXPECT_GE(objective(m, c), objective(mu.col(c), c) - 1e-9 * scale);
    }
}

}  // namespace
}  // namespace lobe
