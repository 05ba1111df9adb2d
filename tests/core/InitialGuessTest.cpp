// The section 6.1 initial guess, both methods: bounded and finite on hostile
// data, lobe centres recovered from separable data (Paper), and a guess that
// already explains most of a measured-like material.

#include "lobe/fit/InitialGuess.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "ModelTestUtil.h"
#include "lobe/btf/Btf.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/synth/MaterialGenerator.h"

namespace lobe {
namespace {

// bMax as TexelFitter computes it (section 7.2, scaled by muBoundScale).
double boundOf(const Btf& btf, const FitSettings& s) {
  double m = 0.0;
  for (float v : btf.data()) m = std::max(m, double(std::abs(v)));
  return s.muBoundScale * m;
}

std::vector<double> guessAll(const Btf& btf, const FitSettings& s, double bMax) {
  const ParameterLayout L = s.layout();
  const std::vector<double> alphas = initialAlphas(L.Np, s.seed, 0);
  std::vector<double> x(std::size_t(btf.texelCount()) * L.size());
  for (int t = 0; t < btf.texelCount(); ++t)
    initialGuess(btf, t, s, alphas, bMax, x.data() + std::size_t(t) * L.size());
  return x;
}

// SE ratio in percent over all texels (docs/MODEL.md, "Metrics").
double seRatioPercent(const Btf& btf, const ParameterLayout& L, const std::vector<double>& x) {
  const Sampling& S = btf.sampling();
  double err = 0.0, ref = 0.0;
  for (int t = 0; t < btf.texelCount(); ++t)
    for (int k = 0; k < S.pairCount(); ++k) {
      const Eigen::Vector3d v =
          model::evaluate(L, x.data() + std::size_t(t) * L.size(), S.light(k).w, S.view(k).w);
      for (int c = 0; c < 3; ++c) {
        const double r = btf.at(t, k, c);
        err += (v[c] - r) * (v[c] - r);
        ref += r * r;
      }
    }
  return 100.0 * err / ref;
}

double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 /
         std::numbers::pi;
}

class InitialGuessMethods : public ::testing::TestWithParam<InitialGuessMethod> {
 protected:
  // Np = 4 exercises a random extra alpha; the bandwidth bounds exclude 0 so that
  // flat factors must be clamped too.
  FitSettings settings() const {
    FitSettings s;
    s.initialGuess = GetParam();
    s.lobes = 4;
    s.variates = 4;
    s.lambdaMin = 0.5;
    s.lambdaMax = 20.0;
    return s;
  }

  void expectBounded(const Btf& btf, const std::string& what) const {
    const FitSettings s = settings();
    const ParameterLayout L = s.layout();
    const double bMax = boundOf(btf, s);
    const std::vector<double> x = guessAll(btf, s, bMax);
    for (int t = 0; t < btf.texelCount(); ++t) {
      const double* p = x.data() + std::size_t(t) * L.size();
      for (int i = 0; i < L.size(); ++i) ASSERT_TRUE(std::isfinite(p[i])) << what << " " << i;
      for (int j = 0; j < L.J; ++j) {
        for (int c = 0; c < 3; ++c) EXPECT_LE(std::abs(p[L.mu(j, c)]), bMax) << what;
        for (int n = 0; n < L.Np; ++n) {
          EXPECT_GE(p[L.lambda(j, n)], s.lambdaMin) << what;
          EXPECT_LE(p[L.lambda(j, n)], s.lambdaMax) << what;
          const Eigen::Vector3d xi(p[L.xi(j, n)], p[L.xi(j, n) + 1], p[L.xi(j, n) + 2]);
          EXPECT_NEAR(xi.norm(), 1.0, 1e-9) << what;
        }
      }
      for (int i = 0; i < 2 * L.Np; ++i) EXPECT_LE(std::abs(p[L.alphaOffset() + i]), 1.0) << what;
    }
    // A black texel has nothing to explain: every coefficient must be exactly 0.
    if (bMax == 0.0) {
      for (int j = 0; j < L.J; ++j) EXPECT_EQ(x[L.mu(j, 0)], 0.0) << what;
    }
  }
};

TEST_P(InitialGuessMethods, FiniteAndBoundedOnRandomData) {
  expectBounded(testing::randomBtf(2, Sampling::ubo2003(), 7), "random");
  // More lights than views, grazing and coincident directions (ModelTestUtil.h).
  expectBounded(testing::randomBtf(2, testing::randomSampling(13, 7, 85.0, 3), 5), "13 x 7");
}

TEST_P(InitialGuessMethods, FiniteAndZeroOnBlackData) {
  expectBounded(Btf(1, 1, Sampling::ubo2003()), "black");
}

TEST_P(InitialGuessMethods, FiniteAndBoundedOnHugeDynamicRange) {
  Btf scaled = testing::randomBtf(1, Sampling::ubo2003(), 8);
  for (float& v : scaled.data()) v *= 1e6f;
  expectBounded(scaled, "1e6-scaled");
  // Log-uniform over 1e-6 .. 1e6 within one texel.
  Btf wide(1, 1, Sampling::ubo2003());
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> e(-6.0, 6.0);
  for (float& v : wide.data()) v = float(std::pow(10.0, e(rng)));
  expectBounded(wide, "1e-6..1e6");
}

// A measured-like material (cast shadows, masking, GGX): the guess alone must
// already explain most of the energy; the zero model's SE ratio is 100 %.
TEST_P(InitialGuessMethods, FarBelowTheZeroModelOnASyntheticMaterial) {
  const Btf btf = synth::generate({"default", 2, 2});
  FitSettings s;
  s.initialGuess = GetParam();
  const double se = seRatioPercent(btf, s.layout(), guessAll(btf, s, boundOf(btf, s)));
  EXPECT_LT(se, 20.0);
}

INSTANTIATE_TEST_SUITE_P(Both, InitialGuessMethods,
                         ::testing::Values(InitialGuessMethod::Greedy, InitialGuessMethod::Paper),
                         [](const auto& method) {
                           return method.param == InitialGuessMethod::Greedy ? "Greedy" : "Paper";
                         });

// Data from one lobe that is separable in light x view, with centres between the
// measured directions: stage 1 must find the light centre and stage 2 the view
// centre, to within a few degrees. The second sampling has more lights than
// views, so grouping by the wrong index would show.
TEST(PaperInitialGuess, RecoversTheCentresOfASeparableLobe) {
  struct Truth {
    double lightTheta, lightPhi, lambdaL, viewTheta, viewPhi, lambdaV;
  };
  const Truth truths[] = {{32.0, 41.0, 8.0, 22.0, 200.0, 5.0},
                          {50.0, 275.0, 20.0, 8.0, 95.0, 12.0},
                          {0.0, 0.0, 3.0, 61.0, 130.0, 25.0}};
  const Sampling samplings[] = {Sampling::ubo2003(), testing::randomSampling(120, 60, 80.0, 11)};
  FitSettings s;
  s.initialGuess = InitialGuessMethod::Paper;
  s.lobes = 1;
  s.variates = 3;
  const ParameterLayout L = s.layout();
  for (const Sampling& sampling : samplings)
    for (const Truth& truth : truths) {
      const Eigen::Vector3d xiL = Direction::fromDegrees(truth.lightTheta, truth.lightPhi).w;
      const Eigen::Vector3d xiV = Direction::fromDegrees(truth.viewTheta, truth.viewPhi).w;
      const Eigen::Vector3d mu(0.8, 0.5, 0.2);
      Btf btf(1, 1, sampling);
      const Sampling& S = btf.sampling();
      for (int k = 0; k < S.pairCount(); ++k) {
        const double g = std::exp(truth.lambdaL * (S.light(k).w.dot(xiL) - 1.0) +
                                  truth.lambdaV * (S.view(k).w.dot(xiV) - 1.0));  // Eq. (4)
        for (int c = 0; c < 3; ++c) btf.at(0, k, c) = float(mu[c] * g);
      }
      const std::vector<double> x = guessAll(btf, s, boundOf(btf, s));
      auto centre = [&](int n) {
        return Eigen::Vector3d(x[L.xi(0, n)], x[L.xi(0, n) + 1], x[L.xi(0, n) + 2]);
      };
      const std::string where = std::to_string(S.lightCount()) + " lights, light theta " +
                                std::to_string(truth.lightTheta);
      EXPECT_LT(angleDeg(centre(1), xiL), 1.0) << "light centre, " << where;
      EXPECT_LT(angleDeg(centre(2), xiV), 1.0) << "view centre, " << where;
      EXPECT_LT(seRatioPercent(btf, L, x), 1.0) << where;
    }
}

// The guess is a pure function of its inputs (no hidden state, no randomness
// beyond the alphas): two calls agree bit for bit.
TEST(PaperInitialGuess, IsDeterministic) {
  const Btf btf = synth::generate({"default", 1, 1});
  FitSettings s;
  s.initialGuess = InitialGuessMethod::Paper;
  const double bMax = boundOf(btf, s);
  EXPECT_EQ(guessAll(btf, s, bMax), guessAll(btf, s, bMax));
}

}  // namespace
}  // namespace lobe
