// The spatial smoothness prior of Eq. (15)-(20): gradients against central
// differences (through the centre normalisation), the block mask, the mu
// normal equations against evaluate(), and the brightness scaling of the betas.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "ModelTestUtil.h"
#include "lobe/fit/Smoothness.h"

namespace lobe {
namespace {

// A texel with `count` random neighbours; the parameters come from
// randomParameters (centres of length 0.5..2, so unnormalised).
struct Neighbourhood {
  std::vector<double> x;
  std::vector<std::vector<double>> params;
  std::vector<const double*> pointers() const {
    std::vector<const double*> p;
    for (const auto& v : params) p.push_back(v.data());
    return p;
  }
};

Neighbourhood makeNeighbourhood(const ParameterLayout& L, int count, std::uint64_t seed) {
  Neighbourhood h;
  h.x = testing::randomParameters(L, seed);
  for (int i = 0; i < count; ++i) h.params.push_back(testing::randomParameters(L, seed + 1 + i));
  return h;
}

SmoothnessPrior makePrior(const Neighbourhood& h, std::array<double, 5> beta, double norm2,
                          double weightSum) {
  SmoothnessWeights w;
  w.beta = beta;
  return SmoothnessPrior(w, {h.pointers()}, {norm2}, weightSum);
}

// E_addl of texel 0 at x with x_i stepped by +h and by -h.
std::pair<double, double> evaluateStepped(const SmoothnessPrior& prior, const ParameterLayout& L,
                                          std::vector<double>& x, int i, double h) {
  const double x0 = x[i];
  x[i] = x0 + h;
  const double plus = prior.evaluate(L, 0, x.data(), nullptr, BlockMask::all());
  x[i] = x0 - h;
  const double minus = prior.evaluate(L, 0, x.data(), nullptr, BlockMask::all());
  x[i] = x0;
  return {plus, minus};
}

// Central differences of evaluate() against its analytic gradient, every
// parameter; the step is relative to the parameter so unnormalised centres
// are stepped alike.
void expectGradientMatches(const SmoothnessPrior& prior, const ParameterLayout& L,
                           std::vector<double> x) {
  std::vector<double> g(L.size(), 0.0);
  prior.evaluate(L, 0, x.data(), g.data(), BlockMask::all());
  double gInf = 0.0;
  for (double v : g) gInf = std::max(gInf, std::abs(v));
  ASSERT_GT(gInf, 0.0);
  for (int i = 0; i < L.size(); ++i) {
    const double h = 1e-5 * std::max(1.0, std::abs(x[i]));
    const auto [fPlus, fMinus] = evaluateStepped(prior, L, x, i, h);
    const double fd = (fPlus - fMinus) / (2.0 * h);
    EXPECT_NEAR(g[i], fd, 1e-6 * (std::abs(g[i]) + 1e-3 * gInf)) << "parameter " << i;
  }
}

class SmoothnessGradient : public ::testing::TestWithParam<ParameterLayout> {};

TEST_P(SmoothnessGradient, EachTermMatchesCentralDifferences) {
  const ParameterLayout L = GetParam();
  const Neighbourhood h = makeNeighbourhood(L, 9, 11);
  for (int k = 0; k < 5; ++k) {
    SCOPED_TRACE("term " + std::to_string(k));
    std::array<double, 5> beta{};
    beta[k] = 1.0;
    // norm2 = weightSum = 1, so evaluate() is the bare term of Eq. (16)-(20).
    const SmoothnessPrior prior = makePrior(h, beta, 1.0, 1.0);
    const double E = prior.evaluate(L, 0, h.x.data(), nullptr, BlockMask::all());
    EXPECT_NEAR(E, prior.terms(L, 0, h.x.data())[k], 1e-12 * std::abs(E));
    EXPECT_GT(E, 0.0);
    expectGradientMatches(prior, L, h.x);
  }
}

TEST_P(SmoothnessGradient, WeightedSumMatchesCentralDifferences) {
  const ParameterLayout L = GetParam();
  const Neighbourhood h = makeNeighbourhood(L, 9, 23);
  const std::array<double, 5> beta{0.3, 0.02, 0.004, 0.01, 0.5};
  const double norm2 = 2.5, weightSum = 3.0;
  const SmoothnessPrior prior = makePrior(h, beta, norm2, weightSum);
  const std::array<double, 5> T = prior.terms(L, 0, h.x.data());
  const double expected = beta[0] * weightSum * T[0] + norm2 * (beta[1] * T[1] + beta[2] * T[2] +
                                                                beta[3] * T[3] + beta[4] * T[4]);
  EXPECT_NEAR(prior.evaluate(L, 0, h.x.data(), nullptr, BlockMask::all()), expected,
              1e-12 * expected);
  expectGradientMatches(prior, L, h.x);
}

// The closed-form Hessian diagonal against second differences of evaluate()
// alone (independent of the gradient code), term by term and weighted, and
// against the base class's central differences of the gradient.
TEST_P(SmoothnessGradient, HessianDiagonalMatchesSecondDifferences) {
  const ParameterLayout L = GetParam();
  const Neighbourhood h = makeNeighbourhood(L, 9, 31);
  std::vector<std::array<double, 5>> betas;
  for (int k = 0; k < 5; ++k) {
    std::array<double, 5> beta{};
    beta[k] = 1.0;
    betas.push_back(beta);
  }
  betas.push_back({0.3, 0.02, 0.004, 0.01, 0.5});
  for (const auto& beta : betas) {
    SCOPED_TRACE("betas " + std::to_string(beta[0]) + " " + std::to_string(beta[1]) + " " +
                 std::to_string(beta[2]) + " " + std::to_string(beta[3]) + " " +
                 std::to_string(beta[4]));
    const SmoothnessPrior prior = makePrior(h, beta, 1.7, 2.0);
    std::vector<double> closed(L.size(), 0.0), fromGradient(L.size(), 0.0);
    prior.addHessianDiagonal(L, 0, h.x.data(), closed.data());
    prior.TexelPrior::addHessianDiagonal(L, 0, h.x.data(), fromGradient.data());
    double hInf = 0.0;
    for (double v : closed) hInf = std::max(hInf, std::abs(v));
    ASSERT_GT(hInf, 0.0);
    std::vector<double> x = h.x;
    const double f0 = prior.evaluate(L, 0, x.data(), nullptr, BlockMask::all());
    for (int i = 0; i < L.size(); ++i) {
      const double step = 1e-4 * std::max(1.0, std::abs(x[i]));
      const auto [fPlus, fMinus] = evaluateStepped(prior, L, x, i, step);
      const double second = (fPlus - 2.0 * f0 + fMinus) / (step * step);
      const double tolerance =
          1e-5 * (std::abs(closed[i]) + 1e-3 * hInf) + 1e-14 * f0 / (step * step);
      EXPECT_NEAR(closed[i], second, tolerance) << "parameter " << i;
      EXPECT_NEAR(closed[i], fromGradient[i], 1e-6 * (std::abs(closed[i]) + 1e-3 * hInf))
          << "parameter " << i;
    }
  }
}

TEST_P(SmoothnessGradient, CentresAreNormalisedBeforeUse) {
  const ParameterLayout L = GetParam();
  Neighbourhood h = makeNeighbourhood(L, 5, 31);
  const SmoothnessPrior prior = makePrior(h, {0.1, 0.2, 0.3, 0.4, 0.5}, 1.5, 2.0);
  const double E = prior.evaluate(L, 0, h.x.data(), nullptr, BlockMask::all());
  std::vector<double> g(L.size(), 0.0);
  prior.evaluate(L, 0, h.x.data(), g.data(), BlockMask::all());
  // Stretching a centre changes neither E nor the direction of the gradient's
  // pull; the gradient is tangent to the sphere at that centre.
  std::vector<double> stretched = h.x;
  for (int j = 0; j < L.J; ++j)
    for (int n = 0; n < L.Np; ++n) {
      double dot = 0.0;
      for (int a = 0; a < 3; ++a) {
        stretched[L.xi(j, n) + a] *= 3.0 + j + n;
        dot += g[L.xi(j, n) + a] * h.x[L.xi(j, n) + a];
      }
      EXPECT_NEAR(dot, 0.0, 1e-10 * (1.0 + std::abs(E)));
    }
  EXPECT_NEAR(prior.evaluate(L, 0, stretched.data(), nullptr, BlockMask::all()), E, 1e-12 * E);
}

std::string layoutName(const ::testing::TestParamInfo<ParameterLayout>& param) {
  return "J" + std::to_string(param.param.J) + "Np" + std::to_string(param.param.Np);
}
INSTANTIATE_TEST_SUITE_P(Layouts, SmoothnessGradient,
                         ::testing::Values(ParameterLayout{3, 2}, ParameterLayout{8, 3}),
                         layoutName);

TEST(Smoothness, ZeroCentreIsFiniteAndUnpulled) {
  const ParameterLayout L{3, 2};
  Neighbourhood h = makeNeighbourhood(L, 4, 41);
  for (int a = 0; a < 3; ++a) h.x[L.xi(1, 0) + a] = 0.0;
  const SmoothnessPrior prior = makePrior(h, {0.1, 0.2, 0.3, 0.4, 0.5}, 1.0, 1.0);
  std::vector<double> g(L.size(), 0.0);
  const double E = prior.evaluate(L, 0, h.x.data(), g.data(), BlockMask::all());
  EXPECT_TRUE(std::isfinite(E));
  for (double v : g) EXPECT_TRUE(std::isfinite(v));
  for (int a = 0; a < 3; ++a) EXPECT_EQ(g[L.xi(1, 0) + a], 0.0);
}

TEST(Smoothness, OnlyRequestedBlocksAreWritten) {
  const ParameterLayout L{8, 3};
  const Neighbourhood h = makeNeighbourhood(L, 9, 53);
  const SmoothnessPrior prior = makePrior(h, {0.1, 0.2, 0.3, 0.4, 0.5}, 1.5, 2.0);
  std::vector<double> full(L.size(), 0.0);
  const double E = prior.evaluate(L, 0, h.x.data(), full.data(), BlockMask::all());
  const Block blocks[4] = {Block::Mu, Block::Xi, Block::Lambda, Block::Alpha};
  for (std::uint8_t bits = 0; bits < 16; ++bits) {
    const BlockMask mask{bits};
    constexpr double kSentinel = 7.0;  // the gradient is added, so it must survive
    std::vector<double> g(L.size(), kSentinel);
    EXPECT_EQ(prior.evaluate(L, 0, h.x.data(), g.data(), mask), E);
    for (Block b : blocks)
      for (int i = L.offset(b); i < L.offset(b) + L.blockSize(b); ++i) {
        if (mask.has(b))
          EXPECT_DOUBLE_EQ(g[i], kSentinel + full[i]) << "mask " << int(bits) << " i " << i;
        else
          EXPECT_EQ(g[i], kSentinel) << "mask " << int(bits) << " i " << i;
      }
  }
}

// The fitter minimises sum_c (mu_c^T A mu_c - 2 B_c . mu_c) + const; the prior's
// share of A and B must reproduce evaluate()'s mu part, constant included.
TEST(Smoothness, MuNormalEquationsMatchEvaluate) {
  for (const ParameterLayout L : {ParameterLayout{3, 2}, ParameterLayout{8, 3}}) {
    const Neighbourhood h = makeNeighbourhood(L, 7, 67);
    const double betaMu = 0.37, weightSum = 5.0;
    const SmoothnessPrior prior = makePrior(h, {betaMu, 0.2, 0.3, 0.4, 0.5}, 1.5, weightSum);
    const SmoothnessPrior muOnly = makePrior(h, {betaMu, 0.0, 0.0, 0.0, 0.0}, 1.5, weightSum);

    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    const int J = L.J;
    std::vector<double> A(J * J), B(J * 3);
    for (double& v : A) v = u(rng);
    for (double& v : B) v = u(rng);
    std::vector<double> A0 = A, B0 = B;
    prior.addMuSystem(L, 0, A.data(), B.data());
    for (int i = 0; i < J * J; ++i) A[i] -= A0[i];
    for (int i = 0; i < J * 3; ++i) B[i] -= B0[i];
    for (int j = 0; j < J; ++j)
      for (int k = 0; k < J; ++k)
        if (j != k) {
          EXPECT_EQ(A[j * J + k], 0.0);
        }

    const double beta = betaMu * weightSum;
    double constant = 0.0;
    for (const auto& p : h.params)
      for (int i = L.muOffset(); i < L.muOffset() + L.blockSize(Block::Mu); ++i)
        constant += beta * p[i] * p[i];
    for (int trial = 0; trial < 3; ++trial) {
      std::vector<double> x = testing::randomParameters(L, 100 + trial);
      double quadratic = 0.0;
      for (int c = 0; c < 3; ++c)
        for (int j = 0; j < J; ++j) {
          const double muj = x[L.mu(j, c)];
          for (int k = 0; k < J; ++k) quadratic += muj * A[j * J + k] * x[L.mu(k, c)];
          quadratic -= 2.0 * B[j * 3 + c] * muj;
        }
      const double viaSystem = quadratic + constant;
      EXPECT_NEAR(viaSystem, muOnly.evaluate(L, 0, x.data(), nullptr, BlockMask::all()),
                  1e-12 * std::abs(viaSystem));
      EXPECT_NEAR(viaSystem, beta * prior.terms(L, 0, x.data())[0], 1e-12 * std::abs(viaSystem));
    }
  }
}

TEST(Smoothness, NoNeighboursMeansNoTerm) {
  const ParameterLayout L{8, 3};
  const Neighbourhood h = makeNeighbourhood(L, 3, 71);
  SmoothnessWeights w;
  w.beta = {0.1, 0.2, 0.3, 0.4, 0.5};
  // Texel 0 has neighbours, texel 1 an empty list, texel 2 no entry at all.
  const SmoothnessPrior prior(w, {h.pointers(), {}}, {1.0, 1.0}, 1.0);
  ASSERT_GT(prior.evaluate(L, 0, h.x.data(), nullptr, BlockMask::all()), 0.0);
  for (int texel : {1, 2}) {
    std::vector<double> g(L.size(), 3.0);
    EXPECT_EQ(prior.evaluate(L, texel, h.x.data(), g.data(), BlockMask::all()), 0.0);
    for (double v : g) EXPECT_EQ(v, 3.0);
    for (double v : prior.terms(L, texel, h.x.data())) EXPECT_EQ(v, 0.0);
    std::vector<double> A(L.J * L.J, 2.0), B(L.J * 3, 2.0);
    prior.addMuSystem(L, texel, A.data(), B.data());
    for (double v : A) EXPECT_EQ(v, 2.0);
    for (double v : B) EXPECT_EQ(v, 2.0);
  }
}

// Section 7.1: the betas are relative to ||rho_t||. A texel 1000x brighter has
// mu 1000x larger and ||rho||^2 1e6x larger; its E_addl, like its E_err, grows 1e6x.
TEST(Smoothness, BetasAreRelativeToBrightness) {
  const ParameterLayout L{8, 3};
  Neighbourhood dim = makeNeighbourhood(L, 9, 83);
  Neighbourhood bright = dim;
  auto scaleMu = [&](std::vector<double>& v) {
    for (int i = L.muOffset(); i < L.muOffset() + L.blockSize(Block::Mu); ++i) v[i] *= 1000.0;
  };
  scaleMu(bright.x);
  for (auto& p : bright.params) scaleMu(p);
  const std::array<double, 5> beta{1e-3, 2e-3, 3e-3, 4e-3, 5e-3};
  const double norm2 = 0.8, weightSum = 6561.0;
  const double Edim = makePrior(dim, beta, norm2, weightSum)
                          .evaluate(L, 0, dim.x.data(), nullptr, BlockMask::all());
  const double Ebright = makePrior(bright, beta, norm2 * 1e6, weightSum)
                             .evaluate(L, 0, bright.x.data(), nullptr, BlockMask::all());
  EXPECT_NEAR(Ebright / Edim, 1e6, 1e-6);
}

TEST(Smoothness, BlackTexelFeelsOnlyTheMuTerm) {
  const ParameterLayout L{8, 3};
  const Neighbourhood h = makeNeighbourhood(L, 9, 97);
  const double betaMu = 0.01, weightSum = 4.0;
  const SmoothnessPrior prior = makePrior(h, {betaMu, 0.2, 0.3, 0.4, 0.5}, 0.0, weightSum);
  std::vector<double> g(L.size(), 0.0);
  const double E = prior.evaluate(L, 0, h.x.data(), g.data(), BlockMask::all());
  EXPECT_NEAR(E, betaMu * weightSum * prior.terms(L, 0, h.x.data())[0], 1e-12 * E);
  for (int i = L.xiOffset(); i < L.size(); ++i) EXPECT_EQ(g[i], 0.0) << i;
  for (int i = 0; i < L.xiOffset(); ++i) EXPECT_NE(g[i], 0.0) << i;
}

TEST(Smoothness, RejectsNegativeWeights) {
  SmoothnessWeights w;
  w.beta[2] = -1e-3;
  EXPECT_THROW(SmoothnessPrior(w, {}, {}, 1.0), std::exception);
  EXPECT_THROW(SmoothnessPrior(SmoothnessWeights{}, {}, {-1.0}, 1.0), std::exception);
}

}  // namespace
}  // namespace lobe
