// Upsampling, Eq. (13)-(14): blend weights recovered from children that are
// exact blends of their parents, the clipped parent windows, the parameter
// blend with renormalised centres and bounds, and the degenerate fallbacks.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "ModelTestUtil.h"
#include "lobe/fit/Upsampling.h"

namespace lobe {
namespace {

// P parents of K x 3 random values in [0, 1], as a BTF level holds them.
std::vector<std::vector<float>> randomParents(int P, int K, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<std::vector<float>> parents(P, std::vector<float>(3 * K));
  for (auto& p : parents)
    for (float& v : p) v = u(rng);
  return parents;
}

std::vector<const float*> pointers(const std::vector<std::vector<float>>& data) {
  std::vector<const float*> p;
  for (const auto& d : data) p.push_back(d.data());
  return p;
}

std::vector<double> blendData(const std::vector<std::vector<float>>& parents,
                              const std::vector<double>& w) {
  std::vector<double> out(parents[0].size(), 0.0);
  for (std::size_t p = 0; p < parents.size(); ++p)
    for (std::size_t i = 0; i < out.size(); ++i) out[i] += w[p] * parents[p][i];
  return out;
}

std::vector<float> toFloat(const std::vector<double>& v) {
  return {v.begin(), v.end()};
}

// ||child - sum w parent||^2 / ||child||^2, in double.
double relativeResidual(const std::vector<float>& child,
                        const std::vector<std::vector<float>>& parents,
                        const std::vector<double>& w) {
  const std::vector<double> model = blendData(parents, w);
  double r2 = 0.0, c2 = 0.0;
  for (std::size_t i = 0; i < child.size(); ++i) {
    r2 += (child[i] - model[i]) * (child[i] - model[i]);
    c2 += double(child[i]) * child[i];
  }
  return r2 / c2;
}

TEST(Upsampling, ExactBlendGivesItsWeightsBack) {
  const int P = 9, K = 500;
  const auto parents = randomParents(P, K, 1);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> w(P);
  for (double& v : w) v = u(rng);  // negative weights included
  const std::vector<float> child = toFloat(blendData(parents, w));

  const std::vector<double> got = upsamplingWeights(child.data(), pointers(parents), K, {}, 4);
  ASSERT_EQ(got.size(), std::size_t(P));
  for (int p = 0; p < P; ++p) EXPECT_NEAR(got[p], w[p], 1e-6) << p;
  EXPECT_LT(relativeResidual(child, parents, got), 1e-12);

  // Uniform weights passed explicitly are the same problem.
  const std::vector<double> explicitOnes =
      upsamplingWeights(child.data(), pointers(parents), std::vector<float>(K, 1.0f), 4);
  for (int p = 0; p < P; ++p) EXPECT_NEAR(explicitOnes[p], got[p], 1e-12) << p;
}

TEST(Upsampling, PairWeightsWeightTheResidual) {
  const int P = 9, K = 600;
  const auto parents = randomParents(P, K, 3);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> w(P);
  for (double& v : w) v = u(rng);
  std::vector<float> child = toFloat(blendData(parents, w));

  // Pairs of zero weight may hold anything: the blend still comes back.
  std::vector<float> pairWeights(K);
  std::uniform_real_distribution<float> positive(0.1f, 2.0f);
  for (int k = 0; k < K; ++k) {
    pairWeights[k] = k % 3 == 0 ? 0.0f : positive(rng);
    if (k % 3 == 0)
      for (int c = 0; c < 3; ++c) child[3 * k + c] = 50.0f * float(u(rng));
  }
  const std::vector<double> got =
      upsamplingWeights(child.data(), pointers(parents), pairWeights, 0);
  for (int p = 0; p < P; ++p) EXPECT_NEAR(got[p], w[p], 1e-6) << p;

  // A child that is no blend: the weighted normal equations, solved densely.
  std::vector<float> noisy(3 * K);
  for (float& v : noisy) v = float(u(rng));
  Eigen::MatrixXd M(3 * K, P);
  Eigen::VectorXd b(3 * K);
  for (int k = 0; k < K; ++k)
    for (int c = 0; c < 3; ++c) {
      const double s = std::sqrt(double(pairWeights[k]));
      for (int p = 0; p < P; ++p) M(3 * k + c, p) = s * parents[p][3 * k + c];
      b(3 * k + c) = s * noisy[3 * k + c];
    }
  const Eigen::VectorXd reference = M.colPivHouseholderQr().solve(b);
  const std::vector<double> fitted =
      upsamplingWeights(noisy.data(), pointers(parents), pairWeights, 0);
  for (int p = 0; p < P; ++p) EXPECT_NEAR(fitted[p], reference(p), 1e-7) << p;
}

TEST(Upsampling, WindowsAreClippedAtTheLevelEdges) {
  const int W = 5, H = 4;  // parent level; the child level is 10 x 8
  struct Case {
    int x, y, r;
    std::vector<int> parents;
    int centre;
  };
  const std::vector<Case> cases = {
      {0, 0, 1, {0, 1, 5, 6}, 0},                       // corner
      {9, 7, 1, {13, 14, 18, 19}, 3},                   // opposite corner, parent (4, 3)
      {4, 0, 1, {1, 2, 3, 6, 7, 8}, 1},                 // top edge, parent (2, 0)
      {0, 5, 1, {5, 6, 10, 11, 15, 16}, 2},             // left edge, parent (0, 2)
      {5, 5, 1, {6, 7, 8, 11, 12, 13, 16, 17, 18}, 4},  // interior, parent (2, 2)
      {5, 5, 0, {12}, 0},                               // radius 0: the parent alone
      {9, 7, 0, {19}, 0},
      {0, 0, 2, {0, 1, 2, 5, 6, 7, 10, 11, 12}, 0},              // radius 2 at a corner
      {8, 2, 2, {2, 3, 4, 7, 8, 9, 12, 13, 14, 17, 18, 19}, 5},  // parent (4, 1)
  };
  for (const Case& c : cases) {
    SCOPED_TRACE("child (" + std::to_string(c.x) + ", " + std::to_string(c.y) + ") r " +
                 std::to_string(c.r));
    EXPECT_EQ(parentWindow(c.x, c.y, W, H, c.r), c.parents);
    EXPECT_EQ(parentWindowCentre(c.x, c.y, W, H, c.r), c.centre);
  }
  // Every child of the level: the window's size and its centre's parent.
  for (int r = 0; r <= 2; ++r)
    for (int y = 0; y < 2 * H; ++y)
      for (int x = 0; x < 2 * W; ++x) {
        const int px = x / 2, py = y / 2;
        const int nx = std::min(px + r, W - 1) - std::max(px - r, 0) + 1;
        const int ny = std::min(py + r, H - 1) - std::max(py - r, 0) + 1;
        const std::vector<int> window = parentWindow(x, y, W, H, r);
        ASSERT_EQ(int(window.size()), nx * ny);
        EXPECT_EQ(window[parentWindowCentre(x, y, W, H, r)], py * W + px);
        EXPECT_TRUE(std::is_sorted(window.begin(), window.end()));
      }
}

TEST(Upsampling, BlendReproducesAParentAndNormalisesCentres) {
  const ParameterLayout L{8, 3};
  std::vector<std::vector<double>> parents;
  for (int p = 0; p < 9; ++p) parents.push_back(testing::randomParameters(L, 10 + p));
  std::vector<const double*> pp;
  for (const auto& p : parents) pp.push_back(p.data());
  const std::vector<double> lower(L.size(), -100.0), upper(L.size(), 100.0);
  std::vector<double> out(L.size());

  std::vector<double> w(9, 0.0);
  w[0] = 1.0;
  blendParameters(L, pp, w, lower.data(), upper.data(), out.data());
  std::vector<double> expected = parents[0];
  for (int j = 0; j < L.J; ++j)
    for (int n = 0; n < L.Np; ++n) {
      double* xi = expected.data() + L.xi(j, n);
      const double norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
      for (int a = 0; a < 3; ++a) xi[a] /= norm;
    }
  for (int i = 0; i < L.size(); ++i) EXPECT_NEAR(out[i], expected[i], 1e-15) << i;

  // Any blend: unit centres, and lobe j is the blend of the parents' lobe j.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 1.0);
  for (double& v : w) v = u(rng);
  blendParameters(L, pp, w, lower.data(), upper.data(), out.data());
  for (int j = 0; j < L.J; ++j) {
    for (int c = 0; c < 3; ++c) {
      double mu = 0.0;
      for (int p = 0; p < 9; ++p) mu += w[p] * parents[p][L.mu(j, c)];
      EXPECT_NEAR(out[L.mu(j, c)], mu, 1e-14);
    }
    for (int n = 0; n < L.Np; ++n) {
      const double* xi = out.data() + L.xi(j, n);
      EXPECT_NEAR(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2], 1.0, 1e-14);
    }
  }
}

TEST(Upsampling, BlendIsClampedToTheBounds) {
  const ParameterLayout L{3, 2};
  std::vector<std::vector<double>> parents = {testing::randomParameters(L, 1),
                                              testing::randomParameters(L, 2)};
  const std::vector<const double*> pp = {parents[0].data(), parents[1].data()};
  std::vector<double> lower(L.size(), -1e9), upper(L.size(), 1e9);
  for (int i = L.muOffset(); i < L.muOffset() + L.blockSize(Block::Mu); ++i)
    lower[i] = -0.1, upper[i] = 0.1;
  for (int i = L.lambdaOffset(); i < L.lambdaOffset() + L.blockSize(Block::Lambda); ++i)
    lower[i] = 2.0, upper[i] = 3.0;
  std::vector<double> out(L.size());
  blendParameters(L, pp, {3.0, -1.5}, lower.data(), upper.data(), out.data());
  bool sawClamp = false;
  for (int i = 0; i < L.size(); ++i) {
    EXPECT_GE(out[i], lower[i]) << i;
    EXPECT_LE(out[i], upper[i]) << i;
    sawClamp |= out[i] == lower[i] || out[i] == upper[i];
  }
  EXPECT_TRUE(sawClamp);
  for (int i = L.alphaOffset(); i < L.size(); ++i)  // unclamped numbers are the plain blend
    EXPECT_NEAR(out[i], 3.0 * parents[0][i] - 1.5 * parents[1][i], 1e-14);
}

TEST(Upsampling, CollapsedCentreTakesTheDominantParents) {
  const ParameterLayout L{2, 1};
  std::vector<double> a = testing::randomParameters(L, 5), b = a;
  for (int a3 = 0; a3 < 3; ++a3) b[L.xi(1, 0) + a3] = -a[L.xi(1, 0) + a3] * (0.4 / 0.6);
  std::vector<double> out(L.size());
  blendParameters(L, {a.data(), b.data()}, {0.4, 0.6}, nullptr, nullptr, out.data());
  const double* xi = b.data() + L.xi(1, 0);
  const double norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
  for (int a3 = 0; a3 < 3; ++a3) EXPECT_NEAR(out[L.xi(1, 0) + a3], xi[a3] / norm, 1e-15);
}

TEST(Upsampling, DegenerateChildrenFallBackOrStayFinite) {
  const int P = 9, K = 300, centre = 4;
  const auto parents = randomParents(P, K, 9);
  std::vector<double> fallback(P, 0.0);
  fallback[centre] = 1.0;

  const std::vector<float> black(3 * K, 0.0f);
  EXPECT_EQ(upsamplingWeights(black.data(), pointers(parents), K, {}, centre), fallback);

  std::vector<float> nonFinite = parents[2];
  nonFinite[17] = std::nanf("");
  EXPECT_EQ(upsamplingWeights(nonFinite.data(), pointers(parents), K, {}, centre), fallback);

  const std::vector<std::vector<float>> blackParents(P, std::vector<float>(3 * K, 0.0f));
  EXPECT_EQ(upsamplingWeights(parents[0].data(), pointers(blackParents), K, {}, centre), fallback);

  // Identical parents (a flat region): the ridge picks finite weights that
  // still reproduce the child.
  const std::vector<std::vector<float>> flat(P, parents[0]);
  std::vector<float> child(3 * K);
  for (int i = 0; i < 3 * K; ++i) child[i] = 0.7f * parents[0][i];
  const std::vector<double> w = upsamplingWeights(child.data(), pointers(flat), K, {}, centre);
  for (double v : w) EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(std::accumulate(w.begin(), w.end(), 0.0), 0.7, 1e-6);
  EXPECT_LT(relativeResidual(child, flat, w), 1e-12);
}

}  // namespace
}  // namespace lobe
