// Lobe correspondence: the Hungarian assignment against brute force over all
// permutations, alignment undoing a known shuffle of a perturbed texel, and the
// model value unchanged by any reordering (Eq. 8 is a sum over lobes).

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "ModelTestUtil.h"
#include "lobe/fit/LobeCorrespondence.h"
#include "lobe/model/SrbfReference.h"

namespace lobe {
namespace {

double assignmentCost(const std::vector<double>& cost, int n, const std::vector<int>& col) {
  double c = 0.0;
  for (int i = 0; i < n; ++i) c += cost[std::size_t(i) * n + col[i]];
  return c;
}

TEST(LobeCorrespondence, AssignmentIsOptimalAgainstEveryPermutation) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  for (int n = 1; n <= 7; ++n)
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> cost(std::size_t(n) * n);
      for (double& c : cost) c = trial % 3 == 0 ? std::floor(u(rng)) : u(rng);  // with ties
      const std::vector<int> col = minimumCostAssignment(cost, n);
      std::vector<int> sorted = col;
      std::sort(sorted.begin(), sorted.end());
      std::vector<int> perm(n);
      std::iota(perm.begin(), perm.end(), 0);
      ASSERT_EQ(sorted, perm) << "not a permutation, n = " << n;
      double best = std::numeric_limits<double>::infinity();
      do best = std::min(best, assignmentCost(cost, n, perm));
      while (std::next_permutation(perm.begin(), perm.end()));
      EXPECT_NEAR(assignmentCost(cost, n, col), best, 1e-9) << "n = " << n;
    }
}

TEST(LobeCorrespondence, NonFiniteCostsStillGiveAPermutation) {
  const int n = 4;
  std::vector<double> cost(n * n, 1.0);
  for (int j = 0; j < n; ++j) cost[n + j] = std::numeric_limits<double>::quiet_NaN();
  std::vector<int> col = minimumCostAssignment(cost, n);
  std::sort(col.begin(), col.end());
  EXPECT_EQ(col, (std::vector<int>{0, 1, 2, 3}));
}

TEST(LobeCorrespondence, AlignmentUndoesAShuffleOfAPerturbedTexel) {
  const ParameterLayout L{8, 3};
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.02);
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> ref = testing::randomParameters(L, 100 + trial, 0.5, 30.0);
    // A neighbour: the same lobes, slightly changed, in a random order.
    std::vector<double> near = ref;
    for (double& v : near) v += noise(rng);
    std::vector<int> shuffle(L.J);
    std::iota(shuffle.begin(), shuffle.end(), 0);
    std::shuffle(shuffle.begin(), shuffle.end(), rng);
    std::vector<double> x = near;
    permuteLobes(L, shuffle, x.data());
    EXPECT_TRUE(alignLobes(L, ref.data(), x.data()) ||
                std::is_sorted(shuffle.begin(), shuffle.end()));
    for (int i = 0; i < L.size(); ++i) EXPECT_EQ(x[i], near[i]) << "trial " << trial << " i " << i;
    EXPECT_FALSE(alignLobes(L, ref.data(), x.data())) << "aligning twice changes nothing";
  }
}

TEST(LobeCorrespondence, ReorderingLeavesTheModelUnchanged) {
  const ParameterLayout L{6, 3};
  const std::vector<double> x = testing::randomParameters(L, 11);
  std::vector<double> y = x;
  permuteLobes(L, {5, 2, 0, 4, 1, 3}, y.data());
  EXPECT_NE(x, y);
  for (int alpha = 0; alpha < L.Np; ++alpha)
    EXPECT_EQ(x[L.alpha(alpha, 0)], y[L.alpha(alpha, 0)]) << "alphas belong to the texel";
  const Eigen::Vector3d l = Eigen::Vector3d(0.3, -0.2, 0.9).normalized();
  const Eigen::Vector3d v = Eigen::Vector3d(-0.5, 0.1, 0.8).normalized();
  const Eigen::Vector3d a = model::evaluate(L, x.data(), l, v),
                        b = model::evaluate(L, y.data(), l, v);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 1e-12 * (1.0 + std::abs(a[c])));
}

// lobeEnergy is the lobe's integral over the sphere in each variate, up to 2 pi
// per variate: checked against a midpoint quadrature of exp(lambda (xi . w - 1))
// over (cos theta, phi) for one variate, and as a product for three.
TEST(LobeCorrespondence, LobeEnergyIsTheIntegralOverTheSphere) {
  const double pi = 3.14159265358979323846;
  auto integral = [&](double lambda, const Eigen::Vector3d& xi) {
    const int n = 800;
    double sum = 0.0;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const double z = -1.0 + 2.0 * (a + 0.5) / n, phi = 2.0 * pi * (b + 0.5) / n;
        const double r = std::sqrt(1.0 - z * z);
        const Eigen::Vector3d w(r * std::cos(phi), r * std::sin(phi), z);
        sum += std::exp(lambda * (xi.dot(w) - 1.0));
      }
    return sum * (2.0 / n) * (2.0 * pi / n);
  };
  const Eigen::Vector3d xi = Eigen::Vector3d(0.3, -0.4, 0.8).normalized();
  for (double lambda : {0.0, 0.1, 2.0, 9.0}) {
    const ParameterLayout L{1, 1};
    std::vector<double> x(L.size(), 0.0);
    x[L.mu(0, 0)] = 0.5;
    x[L.mu(0, 1)] = 0.25;
    x[L.mu(0, 2)] = 0.25;
    for (int a = 0; a < 3; ++a) x[L.xi(0, 0) + a] = xi[a];
    x[L.lambda(0, 0)] = lambda;
    const double expected = integral(lambda, xi) / (2.0 * pi);
    EXPECT_NEAR(lobeEnergy(L, x.data(), 0), expected, 1e-4 * expected) << lambda;
  }
  const ParameterLayout L3{1, 3};
  std::vector<double> x(L3.size(), 0.0);
  x[L3.mu(0, 0)] = 1.0;
  const double lambdas[] = {0.5, 3.0, 12.0};
  double product = 1.0;
  for (int n = 0; n < 3; ++n) {
    x[L3.xi(0, n) + 2] = 1.0;
    x[L3.lambda(0, n)] = lambdas[n];
    product *= integral(lambdas[n], Eigen::Vector3d::UnitZ()) / (2.0 * pi);
  }
  EXPECT_NEAR(lobeEnergy(L3, x.data(), 0), product, 1e-4 * product);
}

// energyOrder: the mean energy over texels decides, one order for all of them.
TEST(LobeCorrespondence, EnergyOrderSortsByMeanEnergyOverTexels) {
  const ParameterLayout L{3, 1};
  const int texels = 4;
  std::vector<double> params(std::size_t(texels) * L.size(), 0.0);
  // Lobe energies per texel (mu in the red channel, lambda = 0: energy 2 mu).
  const double mu[4][3] = {{1.0, 5.0, 2.0}, {1.0, 0.5, 2.0}, {1.0, 0.5, 2.0}, {1.0, 0.5, 2.0}};
  for (int t = 0; t < texels; ++t)
    for (int j = 0; j < L.J; ++j) {
      double* x = params.data() + std::size_t(t) * L.size();
      x[L.mu(j, 0)] = mu[t][j];
      x[L.xi(j, 0) + 2] = 1.0;
    }
  // Means: lobe 0: 1, lobe 1: 1.625, lobe 2: 2 (the first texel alone would say 1, 0, 2).
  EXPECT_EQ(energyOrder(L, params), (std::vector<int>{2, 1, 0}));
}

}  // namespace
}  // namespace lobe
