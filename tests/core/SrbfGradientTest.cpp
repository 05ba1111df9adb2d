// The analytic gradients of Eq. (10) against central finite differences of the
// double reference, and the float CPU kernel against the double reference.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ModelTestUtil.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/model/ModelConstants.h"
#include "lobe/model/SrbfReference.h"

namespace lobe {
namespace {

using testing::randomBtf;
using testing::randomParameters;
using testing::randomSampling;

double infNorm(const std::vector<double>& g) {
  double m = 0.0;
  for (double v : g) m = std::max(m, std::abs(v));
  return m;
}

// Central differences with h = 1e-6 (1 + |x_i|), Richardson-extrapolated with h/2.
// Truncation error is O(h^4 f^(5)); that matters near the Eq. (12) guard, where
// derivatives of psi grow like 1/eps^k (eps = 1e-3): h^4 / eps^5 = 1e-9, whereas a
// plain central difference (h^2 / eps^3 = 1e-3) would be too coarse there. Rounding: each f is a
// sum of 3K terms with relative error about 3K * 1.1e-16 < 1e-13 for K <= 100, so the difference
// quotient carries an absolute noise of at most 1e-13 |f| / h (2e-13 after extrapolation). We allow
// that noise plus 1e-6 relative to max(|g_i|, 1e-2 ||g||_inf); a wrong factor,
// sign or missing term errs by O(1) relative and fails.
void expectGradientMatchesFiniteDifferences(const ParameterLayout& L, std::vector<double> x,
                                            const Btf& btf, const char* what) {
  std::vector<double> g(L.size());
  const double f0 = model::objective(L, x.data(), btf.sampling(), btf.abrdf(0), g.data());
  const double gInf = infNorm(g);
  ASSERT_GT(gInf, 1e-3 * std::abs(f0)) << what << ": the point must have active lobes";
  for (int i = 0; i < L.size(); ++i) {
    const double h = 1e-6 * (1.0 + std::abs(x[i]));
    const double xi = x[i];
    auto central = [&](double step) {
      x[i] = xi + step;
      const double fp = model::objective(L, x.data(), btf.sampling(), btf.abrdf(0), nullptr);
      x[i] = xi - step;
      const double fm = model::objective(L, x.data(), btf.sampling(), btf.abrdf(0), nullptr);
      x[i] = xi;
      return (fp - fm) / (2 * step);
    };
    // Richardson extrapolation of two central differences: O(h^4) truncation.
    const double fd = (4.0 * central(h / 2) - central(h)) / 3.0;
    const double scale = std::max(std::abs(g[i]), 1e-2 * gInf);
    EXPECT_NEAR(g[i], fd, 1e-6 * scale + 2e-13 * std::abs(f0) / h) << what << ": component " << i;
  }
}

TEST(SrbfGradient, MatchesFiniteDifferencesAtRandomPoints) {
  for (int seed = 1; seed <= 5; ++seed) {
    const ParameterLayout L{3, 3};
    const Btf btf = randomBtf(1, randomSampling(6, 5, 80.0, seed), seed);
    expectGradientMatchesFiniteDifferences(L, randomParameters(L, 100 + seed, 0.5, 4.0), btf,
                                           "random");
  }
}

TEST(SrbfGradient, MatchesFiniteDifferencesWithSixVariates) {
  const ParameterLayout L{2, 6};
  const Btf btf = randomBtf(1, randomSampling(5, 5, 70.0, 7), 7);
  expectGradientMatchesFiniteDifferences(L, randomParameters(L, 77, 0.2, 2.0), btf, "Np=6");
}

TEST(SrbfGradient, MatchesFiniteDifferencesAtBandwidthBounds) {
  const ParameterLayout L{2, 3};
  const Btf btf = randomBtf(1, randomSampling(6, 6, 85.0, 11), 11);
  auto x = randomParameters(L, 12);
  // Section 7.2 bounds: +32 on one lobe; -32 on a variate whose centre sits on
  // its psi so that the exponent stays below the cap (and 0 elsewhere).
  for (int n = 0; n < L.Np; ++n) x[L.lambda(0, n)] = 32.0;
  x[L.lambda(1, 0)] = -32.0;
  x[L.lambda(1, 1)] = 0.0;
  x[L.lambda(1, 2)] = 1.0;
  for (int a = 0; a < 3; ++a) x[L.xi(1, 0) + a] = a == 2 ? 1.0 : 0.0;
  // Keep -32 (d - 1) below kExponentMax = 20: d > 0.375 for every pair.
  std::vector<double> g(L.size());
  expectGradientMatchesFiniteDifferences(L, x, btf, "bandwidth bounds");
}

TEST(SrbfGradient, MatchesFiniteDifferencesAtGrazingAngles) {
  const ParameterLayout L{3, 3};
  // Every direction at 89 degrees from the normal.
  std::vector<Direction> dirs;
  for (int i = 0; i < 6; ++i) dirs.push_back(Direction::fromDegrees(89.0, 60.0 * i + 7.0));
  const Btf btf = randomBtf(1, Sampling(dirs, dirs), 21);
  expectGradientMatchesFiniteDifferences(L, randomParameters(L, 22, 0.5, 4.0), btf,
                                         "grazing 89 deg");
}

TEST(SrbfGradient, MatchesFiniteDifferencesNearDegenerateParameterization) {
  const ParameterLayout L{2, 3};
  const Btf btf = randomBtf(1, randomSampling(5, 5, 60.0, 31), 31);
  auto x = randomParameters(L, 32, 0.5, 4.0);
  // alpha_1 l + alpha_2 v near zero: (1, -1) for l = v (an exact zero at pair 0),
  // a tiny pair, and (0.5, 0.5) which vanishes for l = -v (not in the hemisphere,
  // but close at grazing).
  x[L.alpha(0, 0)] = 1.0;
  x[L.alpha(0, 1)] = -1.0;
  x[L.alpha(1, 0)] = 2e-3;
  x[L.alpha(1, 1)] = -1e-3;
  x[L.alpha(2, 0)] = 0.5;
  x[L.alpha(2, 1)] = 0.5;
  expectGradientMatchesFiniteDifferences(L, x, btf, "degenerate Eq. (12)");
}

TEST(SrbfGradient, GuardIsContinuousThroughZero) {
  const Eigen::Vector3d l = Direction::fromDegrees(30, 40).w;
  // psi(t, -t) at l = v is exactly zero; nearby it is tiny and finite.
  for (double t : {0.0, 1e-9, 1e-6, 1e-3}) {
    const auto p = model::psi(t, -t, l, l);
    EXPECT_TRUE(p.allFinite());
    EXPECT_LE(p.norm(), 1e-12);
  }
  // Far from zero it is the normalised vector to the stated 5e-5.
  const auto h = model::psi(1.0, 1.0, l, Direction::fromDegrees(50, 200).w);
  EXPECT_NEAR(h.norm(), 1.0, 5e-5);
}

TEST(SrbfGradient, ValueNeverOverflowsAtNegativeBandwidths) {
  const ParameterLayout L{1, 3};
  std::vector<double> x(L.size(), 0.0);
  for (int c = 0; c < 3; ++c) x[L.mu(0, c)] = 1e6;
  for (int n = 0; n < 3; ++n) {
    x[L.xi(0, n) + 2] = -1.0;  // opposite to every measured direction
    x[L.lambda(0, n)] = -32.0;
    x[L.alpha(n, 0)] = 1.0;
  }
  const auto rho = model::evaluate(L, x.data(), Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitZ());
  EXPECT_TRUE(rho.allFinite());
  EXPECT_NEAR(rho[0], 1e6 * std::exp(model::kExponentMax),
              1e6 * std::exp(model::kExponentMax) * 1e-12);
}

// The float kernel (and the double kernel) of the CPU backend against the reference.
void expectBackendMatchesReference(Precision precision, double fTol, double gTol) {
  const ParameterLayout L{8, 3};
  const Sampling sampling = randomSampling(23, 19, 85.0, 41);  // 437 pairs: two chunks and a tail
  const Btf btf = randomBtf(4, sampling, 42);
  CpuGradientBackend backend(precision);
  backend.bind(btf);
  for (int t = 0; t < btf.texelCount(); ++t) {
    auto x = randomParameters(L, 50 + t, -8.0, 32.0);
    if (t == 3) {  // extremes: a degenerate alpha pair and a bandwidth at the bound
      x[L.alpha(0, 0)] = 1.0;
      x[L.alpha(0, 1)] = -1.0;
      x[L.lambda(2, 1)] = 32.0;
    }
    std::vector<double> gRef(L.size()), g(L.size());
    const double fRef = model::objective(L, x.data(), sampling, btf.abrdf(t), gRef.data());
    double f = 0.0;
    EvalItem item{t, x.data(), &f, g.data()};
    backend.evaluate(L, {&item, 1}, BlockMask::all());
    EXPECT_NEAR(f, fRef, fTol * fRef) << "texel " << t;
    const double gInf = infNorm(gRef);
    for (int i = 0; i < L.size(); ++i)
      EXPECT_NEAR(g[i], gRef[i], gTol * gInf) << "texel " << t << " component " << i;
  }
}

// Float: each term is rounded at 6e-8 relative and the chunk sums of 256 terms add
// about sqrt(256) * 6e-8 = 1e-6 relative to the largest partial sums, which are of
// the order of ||g||_inf (more where terms cancel); fastExp adds 2 ulp. 2e-5 of
// ||g||_inf is about 20x that estimate.
TEST(CpuGradientBackend, FloatMatchesDoubleReference) {
  expectBackendMatchesReference(Precision::Float, 2e-5, 2e-5);
}

// The double kernel still reads directions rounded to float (the bound data is
// float for both precisions): a 6e-8 relative change of psi moves exponents of
// |lambda| <= 32 by about 2e-6, hence 1e-5 of ||g||_inf here; what it proves is
// that the float kernel's error above comes from float arithmetic, not a bug.
TEST(CpuGradientBackend, DoubleKernelMatchesReference) {
  expectBackendMatchesReference(Precision::Double, 1e-5, 1e-5);
}

TEST(CpuGradientBackend, MaskedBlocksOnlyWriteTheirGradient) {
  const ParameterLayout L{4, 3};
  const Sampling sampling = randomSampling(7, 7, 75.0, 61);
  const Btf btf = randomBtf(1, sampling, 62);
  CpuGradientBackend backend;
  backend.bind(btf);
  const auto x = randomParameters(L, 63);
  std::vector<double> gAll(L.size()), gLambda(L.size(), 123.0);
  double f1 = 0, f2 = 0;
  EvalItem a{0, x.data(), &f1, gAll.data()}, b{0, x.data(), &f2, gLambda.data()};
  backend.evaluate(L, {&a, 1}, BlockMask::all());
  backend.evaluate(L, {&b, 1}, BlockMask::of(Block::Lambda));
  EXPECT_EQ(f1, f2);
  for (int i = 0; i < L.size(); ++i) {
    const bool inLambda = i >= L.lambdaOffset() && i < L.alphaOffset();
    if (inLambda)
      EXPECT_EQ(gLambda[i], gAll[i]);
    else
      EXPECT_EQ(gLambda[i], 123.0);
  }
}

TEST(CpuGradientBackend, MuSystemReproducesTheObjective) {
  // E(mu) = mu^T A mu - 2 B . mu + rho^T W rho must equal the objective for any mu.
  const ParameterLayout L{5, 3};
  const Sampling sampling = randomSampling(9, 8, 75.0, 71);
  const Btf btf = randomBtf(1, sampling, 72);
  CpuGradientBackend backend(Precision::Double);
  backend.bind(btf);
  const auto x = randomParameters(L, 73);
  std::vector<double> A(L.J * L.J), B(L.J * 3);
  MuSystemItem item{0, x.data(), A.data(), B.data()};
  backend.muSystems(L, {&item, 1});
  double rr = 0.0;
  for (int k = 0; k < sampling.pairCount() * 3; ++k)
    rr += double(btf.abrdf(0)[k]) * btf.abrdf(0)[k];
  double e = rr;
  for (int c = 0; c < 3; ++c)
    for (int j = 0; j < L.J; ++j) {
      e -= 2 * B[j * 3 + c] * x[L.mu(j, c)];
      for (int jj = 0; jj < L.J; ++jj) e += x[L.mu(j, c)] * A[j * L.J + jj] * x[L.mu(jj, c)];
    }
  const double ref = model::objective(L, x.data(), sampling, btf.abrdf(0), nullptr);
  EXPECT_NEAR(e, ref, 1e-9 * ref);
}

}  // namespace
}  // namespace lobe
