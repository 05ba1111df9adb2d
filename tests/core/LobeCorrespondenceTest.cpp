// Lobe correspondence: the Hungarian assignment against brute force over all
// permutations, alignment undoing a known shuffle of a perturbed texel, and the
// model value unchanged by any reordering (Eq. 8 is a sum over lobes).

#include <gtest/gtest.h>

#include <algorithm>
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

}  // namespace
}  // namespace lobe
