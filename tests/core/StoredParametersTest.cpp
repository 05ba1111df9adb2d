// Half-float storage of fitted parameters (project/StoredParameters.h): what is
// kept is half-exact, never worse than rounding each number on its own, and far
// better where coefficients cancel. Errors are checked with the double reference
// (model/SrbfReference.h), not the float kernel that chose them.

#include <gtest/gtest.h>

#include <Imath/half.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "ModelTestUtil.h"
#include "TempDir.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/io/StoreBuild.h"
#include "lobe/model/CoefficientSolve.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/project/Project.h"
#include "lobe/project/StoredParameters.h"

namespace lobe {
namespace {

double toHalf(double v) {
  return double(float(Imath::half(float(v))));
}

double quadratic(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& mu) {
  return (mu.transpose() * A * mu).trace() - 2.0 * (B.transpose() * mu).trace();
}

// Products of J lobes at K random points, with pairs of lobes nearly alike (the
// systems of cancelling coefficients).
Eigen::MatrixXd nearlyDependentProducts(int K, int J, std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Eigen::MatrixXd G(K, J);
  for (int k = 0; k < K; ++k)
    for (int j = 0; j < J; ++j) G(k, j) = j % 2 == 1 ? G(k, j - 1) + 0.01 * g(rng) : g(rng);
  return G;
}

TEST(StoredParameters, SequentialRoundingBeatsRoundingTheExactCoefficients) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  double sequential = 0.0, plain = 0.0;
  for (int trial = 0; trial < 100; ++trial) {
    const int K = 60, J = 6;
    const Eigen::MatrixXd G = nearlyDependentProducts(K, J, rng);
    Eigen::MatrixXd T(K, 3);
    for (int k = 0; k < K; ++k)
      for (int c = 0; c < 3; ++c) T(k, c) = 3.0 * g(rng);
    const model::CoefficientSystem s = model::coefficientSystem(G, Eigen::VectorXd(), T);
    const double floor = quadratic(s.A, s.B, model::solveCoefficients(s.A, s.B, 1e-12));
    const Eigen::MatrixXd mu = sequentialHalfCoefficients(s.A, s.B, -1e4, 1e4);
    Eigen::MatrixXd rounded = model::solveCoefficients(s.A, s.B, 1e-12, -1e4, 1e4);
    for (int j = 0; j < J; ++j)
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(mu(j, c), toHalf(mu(j, c)));
        rounded(j, c) = toHalf(rounded(j, c));
      }
    // What each adds to the least-squares minimum.
    sequential += quadratic(s.A, s.B, mu) - floor;
    plain += quadratic(s.A, s.B, rounded) - floor;
  }
  EXPECT_LT(sequential, 0.75 * plain) << sequential << " against " << plain;
}

TEST(StoredParameters, SequentialRoundingKeepsTheBounds) {
  std::mt19937_64 rng(11);
  const Eigen::MatrixXd G = nearlyDependentProducts(40, 4, rng);
  Eigen::MatrixXd T = Eigen::MatrixXd::Constant(40, 3, 5.0);
  const model::CoefficientSystem s = model::coefficientSystem(G, Eigen::VectorXd(), T);
  const Eigen::MatrixXd mu = sequentialHalfCoefficients(s.A, s.B, 0.0, 2.0);
  EXPECT_GE(mu.minCoeff(), 0.0);
  EXPECT_LE(mu.maxCoeff(), 2.0);
}

TEST(StoredParameters, RoundingSaturatesAtHalfsLargestFiniteValue) {
  EXPECT_EQ(roundToHalf(1e6), 65504.0);
  EXPECT_EQ(roundToHalf(-1e6), -65504.0);
  EXPECT_EQ(roundToHalf(0.1), toHalf(0.1));
  FitSettings settings;
  settings.lobes = 1;
  const ParameterLayout L = settings.layout();
  std::vector<double> x = lobe::testing::randomParameters(L, 3);
  x[std::size_t(L.mu(0, 0))] = 3e5;  // an HDR coefficient beyond half's range
  for (double v : quantiseToHalf(L, x)) EXPECT_TRUE(std::isfinite(v));
}

class StoredParametersStore : public lobe::testing::TempDirTest<> {};

TEST_F(StoredParametersStore, HalfExactNeverWorseAndFarBetterWhereCoefficientsCancel) {
  FitSettings settings;
  settings.lobes = 4;
  settings.variates = 3;
  // The cancelling coefficients below are about 25 times the data's largest value:
  // section 7.2's box (4 b_max by default) is widened to hold them.
  settings.muBoundScale = 64.0;
  const ParameterLayout L = settings.layout();
  const Sampling S = lobe::testing::randomSampling(9, 9, 75.0, 5);
  const int texels = 6;
  std::vector<double> truth;
  for (int t = 0; t < texels; ++t) {
    // Visible lobes: centres near the normal of each variate, bandwidths 2 to 8,
    // alphas halfway, light and view (section 6.1), positive colours.
    std::vector<double> x = lobe::testing::randomParameters(L, 100 + t, 2.0, 8.0);
    for (int j = 0; j < L.J; ++j) {
      for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = 0.2 + 0.1 * std::abs(x[L.mu(j, c)]);
      for (int n = 0; n < L.Np; ++n) {
        x[L.xi(j, n) + 0] *= 0.2;
        x[L.xi(j, n) + 1] *= 0.2;
        x[L.xi(j, n) + 2] = 1.0;
      }
    }
    const double alphas[3][2] = {{1, 1}, {1, 0}, {0, 1}};
    for (int n = 0; n < L.Np; ++n)
      for (int i = 0; i < 2; ++i) x[L.alpha(n, i)] = alphas[n][i];
    if (t % 2 == 0) {
      // Lobe 1 nearly lobe 0, with coefficients that cancel to a small remainder.
      for (int n = 0; n < L.Np; ++n) {
        for (int a = 0; a < 3; ++a) x[L.xi(1, n) + a] = x[L.xi(0, n) + a];
        x[L.lambda(1, n)] = 1.03 * x[L.lambda(0, n)];
      }
      for (int c = 0; c < 3; ++c) {
        x[L.mu(0, c)] = 12.2 + 0.1 * c;
        x[L.mu(1, c)] = -11.8 - 0.1 * c;
      }
    }
    truth.insert(truth.end(), x.begin(), x.end());
  }
  Btf btf(texels, 1, S);
  double inputMax = 0.0;
  for (int t = 0; t < texels; ++t)
    for (int k = 0; k < S.pairCount(); ++k) {
      const Eigen::Vector3d v =
          model::evaluate(L, truth.data() + std::size_t(t) * L.size(), S.light(k).w, S.view(k).w);
      for (int c = 0; c < 3; ++c) {
        btf.at(t, k, c) = float(v[c]);
        inputMax = std::max(inputMax, std::abs(v[c]));
      }
    }
  const TexelStore store = io::writeStore(btf, (dir_ / "cancel.lbtf").string(), 3);
  const Btf kept = store.load();  // the data as half floats, as the fit sees it
  CpuGradientBackend backend;
  const StoredParameters stored = storeAsHalf(store, settings, truth, backend, inputMax, 4);
  ASSERT_EQ(stored.params.size(), truth.size());
  for (double v : stored.params) ASSERT_EQ(v, toHalf(v));
  EXPECT_EQ(quantiseToHalf(L, stored.params), stored.params);

  const std::vector<double> plain = quantiseToHalf(L, truth);
  double sumStored = 0.0;
  for (int t = 0; t < texels; ++t) {
    const std::size_t o = std::size_t(t) * L.size();
    const double eStored = model::objective(L, stored.params.data() + o, S, kept.abrdf(t), nullptr);
    const double ePlain = model::objective(L, plain.data() + o, S, kept.abrdf(t), nullptr);
    EXPECT_LE(eStored, ePlain * (1.0 + 1e-3) + 1e-12) << "texel " << t;
    EXPECT_NEAR(stored.errors[std::size_t(t)], eStored, 1e-3 * eStored + 1e-9) << "texel " << t;
    if (t % 2 == 0) EXPECT_LT(eStored, 0.25 * ePlain) << "texel " << t;
    sumStored += stored.errors[std::size_t(t)];
  }
  EXPECT_DOUBLE_EQ(stored.sums.squaredError, sumStored);
  EXPECT_GE(stored.resolved, texels / 2);
}

}  // namespace
}  // namespace lobe
