// The stiff and extreme cases of `ctest -L numerics` (docs/TESTING.md), at the
// library level: each fit runs on an in-memory BTF through the same TexelFitter /
// HierarchicalFitter as `lobe fit`, and each case asserts
//  - no NaN or Inf in the parameters or the errors,
//  - bounded results: parameters inside the section 7.2 bounds, the reconstruction
//    within a small multiple of the input's range, E_err no worse than the zero model,
//  - the GL backend's f and gradient equal the CPU backend's at the fitted and the
//    extreme parameters (ExtremeCasesGl.cpp holds the comparison).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "ExtremeCases.h"
#include "lobe/btf/Btf.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/util/Log.h"

namespace lobe::numerics {
namespace {

// A fit configuration that is quick but takes every stage (alternation, joint,
// Levenberg-Marquardt polish).
FitSettings quickSettings(int J = 4, int Np = 3) {
  FitSettings s;
  s.lobes = J;
  s.variates = Np;
  s.maxRounds = 1;
  s.jointIterations = 40;
  s.lmIterations = 5;
  s.restarts = 2;
  return s;
}

// One lobe of Eq. (1) around `centre` in the halfway vector with bandwidth lambda.
Eigen::Vector3d halfwayLobe(const Eigen::Vector3d& l, const Eigen::Vector3d& v,
                            const Eigen::Vector3d& centre, double lambda) {
  const Eigen::Vector3d h = (l + v).normalized();
  return Eigen::Vector3d::Constant(std::exp(lambda * (h.dot(centre) - 1.0)));
}

struct FitResult {
  std::vector<double> params;
  std::vector<double> errors;
  std::vector<double> norm2;  // E_err of the zero model, per texel
  FitOutcome outcome;
};

FitResult fitAll(const Btf& btf, const FitSettings& s, Precision precision = Precision::Float) {
  CpuGradientBackend backend(precision);
  TexelFitter fitter(backend, btf, s);
  FitResult r;
  r.outcome = fitter.fit(allTexels(btf), r.params);
  r.errors = fitter.errors(allTexels(btf), r.params);
  r.norm2 = fitter.norm2();
  expectFitIsSane(btf, s, fitter, r.params, r.errors);
  return r;
}

// From extreme parameters x: GL == CPU there, then a refit that stays sane.
void refitFrom(const Btf& btf, const FitSettings& s, std::vector<double> x) {
  expectGlMatchesCpu(btf, s.layout(), x);
  CpuGradientBackend backend;
  TexelFitter fitter(backend, btf, s);
  fitter.refine(allTexels(btf), x);
  expectFitIsSane(btf, s, fitter, x, fitter.errors(allTexels(btf), x));
}

TEST(ExtremeCases, BandwidthsAtBothBounds) {
  // A peak far sharper than lambda_max = 32 allows: the fit must press bandwidths
  // against the upper bound and stay finite there.
  Btf sharp =
      makeBtf(2, Sampling::ubo2003(), [](int t, const auto& l, const auto& v) -> Eigen::Vector3d {
        return halfwayLobe(l, v, Eigen::Vector3d::UnitZ(), t == 0 ? 400.0 : 4000.0);
      });
  const FitSettings s = quickSettings(2);
  const FitResult r = fitAll(sharp, s);
  const ParameterLayout L = s.layout();
  double largest = -1e9;
  for (int t = 0; t < sharp.texelCount(); ++t)
    for (int j = 0; j < L.J; ++j)
      for (int n = 0; n < L.Np; ++n)
        largest = std::max(largest, r.params[std::size_t(t) * L.size() + L.lambda(j, n)]);
  EXPECT_GE(largest, s.lambdaMax - 1e-6) << "no bandwidth reached the upper bound";
  expectGlMatchesCpu(sharp, L, r.params);

  // Every bandwidth at either bound, as a start: the refit stays inside and finite.
  for (double lambda : {s.lambdaMin, s.lambdaMax}) {
    std::vector<double> x = r.params;
    for (int t = 0; t < sharp.texelCount(); ++t)
      for (int j = 0; j < L.J; ++j)
        for (int n = 0; n < L.Np; ++n) x[std::size_t(t) * L.size() + L.lambda(j, n)] = lambda;
    refitFrom(sharp, s, x);
  }
}

TEST(ExtremeCases, LobeNarrowerThanTheSampling) {
  // A delta-like specular peak (lambda = 1e5, 0.26 degrees wide) centred between
  // measured halfway vectors: almost every sample is black, a few are not.
  const Eigen::Vector3d between = Direction::fromDegrees(37.5, 7.5).w;
  Btf btf =
      makeBtf(1, Sampling::ubo2003(), [&](int, const auto& l, const auto& v) -> Eigen::Vector3d {
        return Eigen::Vector3d(0.05, 0.05, 0.05) + 5.0 * halfwayLobe(l, v, between, 1e5);
      });
  const FitResult r = fitAll(btf, quickSettings(3));
  expectGlMatchesCpu(btf, quickSettings(3).layout(), r.params);
}

TEST(ExtremeCases, GrazingDirections85To89Degrees) {
  std::vector<Direction> dirs;
  for (double theta : {85.0, 86.0, 87.0, 88.0, 89.0})
    for (double phi = 0.0; phi < 360.0; phi += 40.0)
      dirs.push_back(Direction::fromDegrees(theta, phi));
  dirs.push_back(Direction::fromDegrees(0.0, 0.0));
  Btf btf =
      makeBtf(2, Sampling(dirs, dirs), [](int t, const auto& l, const auto& v) -> Eigen::Vector3d {
        // Forward scattering at grazing angles, plus a diffuse part with the cosine.
        return Eigen::Vector3d::Constant(0.2 * l.z() + (t + 1) * std::exp(8.0 * (-l.dot(v) - 1.0)));
      });
  const FitSettings s = quickSettings(3);
  const FitResult r = fitAll(btf, s);
  expectGlMatchesCpu(btf, s.layout(), r.params);
}

TEST(ExtremeCases, ParameterizationNearAlpha1LPlusAlpha2VEqualsZero) {
  // UBO2003 measures l = v pairs, so alpha = (1, -1) makes u = alpha_1 l + alpha_2 v
  // exactly zero there (the Eq. 12 guard); start every variate at it and refit.
  Btf btf =
      makeBtf(2, Sampling::ubo2003(), [](int t, const auto& l, const auto& v) -> Eigen::Vector3d {
        return halfwayLobe(l, v, Eigen::Vector3d::UnitZ(), 10.0 + 20.0 * t) +
               0.1 * Eigen::Vector3d::Ones();
      });
  FitSettings s = quickSettings(3);
  FitResult r = fitAll(btf, s);
  const ParameterLayout L = s.layout();
  for (double offset : {0.0, 1e-7, 1e-3}) {
    std::vector<double> x = r.params;
    for (int t = 0; t < btf.texelCount(); ++t)
      for (int n = 0; n < L.Np; ++n) {
        x[std::size_t(t) * L.size() + L.alpha(n, 0)] = 1.0;
        x[std::size_t(t) * L.size() + L.alpha(n, 1)] = -1.0 + offset;
      }
    refitFrom(btf, s, x);
  }
}

TEST(ExtremeCases, AllBlackTexelsAndOneSaturatedTexel) {
  // 3 x 3 texels: black except the centre, which is clipped at the half maximum.
  Btf btf = makeBtf(9, Sampling::ubo2003(), [](int t, const auto&, const auto&) -> Eigen::Vector3d {
    return Eigen::Vector3d::Constant(t == 4 ? 65504.0 : 0.0);
  });
  const FitSettings s = quickSettings(3);
  const FitResult r = fitAll(btf, s);
  const ParameterLayout L = s.layout();
  for (int t = 0; t < 9; ++t) {
    if (t == 4) continue;
    EXPECT_EQ(r.errors[t], 0.0) << "black texel " << t << " is not reconstructed as black";
  }
  // A constant is one lobe of zero bandwidth: the saturated texel is fitted closely.
  EXPECT_LT(r.errors[4], 1e-6 * r.norm2[4]);
  expectGlMatchesCpu(btf, L, r.params);
}

TEST(ExtremeCases, DynamicRangeFrom1eMinus6To1e6) {
  // One material at four scales: nothing may underflow at 1e-6 or overflow at 1e6,
  // and the fit is scale invariant, so each texel's SE ratio must be the same.
  const double scales[] = {1e-6, 1e-2, 1.0, 1e6};
  Btf btf =
      makeBtf(4, Sampling::ubo2003(), [&](int t, const auto& l, const auto& v) -> Eigen::Vector3d {
        const Eigen::Vector3d shape =
            0.3 * l.z() * Eigen::Vector3d(1.0, 0.8, 0.6) +
            halfwayLobe(l, v, Eigen::Vector3d(0.3, 0.0, 0.95).normalized(), 40.0);
        return Eigen::Vector3d(scales[t] * shape);
      });
  const FitSettings s = quickSettings(3);
  auto seRatios = [&](const FitResult& r) {
    std::vector<double> se(4);
    for (int t = 0; t < 4; ++t) se[t] = 100.0 * r.errors[t] / r.norm2[t];
    return se;
  };
  // Invariance is judged on the double kernel, which converges to the same fit at
  // every scale (measured 0.1424..0.1425 %). The float kernel's rounding depends on
  // the scale's mantissa, and the nonconvex fit amplifies that into another stopping
  // point (measured 0.142..0.177 % across scales and builds), so the float fits are
  // held to the accuracy bound and to sanity, not to each other.
  const std::vector<double> seDouble = seRatios(fitAll(btf, s, Precision::Double));
  for (int t = 0; t < 4; ++t) {
    EXPECT_LT(seDouble[t], 1.0) << "scale " << scales[t] << " (double)";
    EXPECT_NEAR(seDouble[t], seDouble[2], 0.01 * seDouble[2])
        << "scale " << scales[t] << ": SE " << seDouble[t] << " % against " << seDouble[2]
        << " % at 1 (double)";
  }
  const FitResult r = fitAll(btf, s);
  const std::vector<double> seFloat = seRatios(r);
  for (int t = 0; t < 4; ++t) EXPECT_LT(seFloat[t], 1.0) << "scale " << scales[t] << " (float)";
  expectGlMatchesCpu(btf, s.layout(), r.params);
}

TEST(ExtremeCases, OneVariateAndSixVariates) {
  Btf btf =
      makeBtf(2, Sampling::ubo2003(), [](int t, const auto& l, const auto& v) -> Eigen::Vector3d {
        return 0.2 * l.z() * Eigen::Vector3d::Ones() +
               halfwayLobe(l, v, Eigen::Vector3d::UnitZ(), 20.0 + 10.0 * t);
      });
  for (int Np : {1, 6}) {
    SCOPED_TRACE("Np = " + std::to_string(Np));
    const FitSettings s = quickSettings(3, Np);
    const FitResult r = fitAll(btf, s);
    expectGlMatchesCpu(btf, s.layout(), r.params);
  }
}

TEST(ExtremeCases, OneLobeAndThirtyTwoLobes) {
  Btf btf =
      makeBtf(1, Sampling::ubo2003(), [](int, const auto& l, const auto& v) -> Eigen::Vector3d {
        return 0.2 * l.z() * Eigen::Vector3d::Ones() +
               halfwayLobe(l, v, Eigen::Vector3d(0.2, 0.1, 0.97).normalized(), 60.0);
      });
  for (int J : {1, 32}) {
    SCOPED_TRACE("J = " + std::to_string(J));
    FitSettings s = quickSettings(J);
    s.jointIterations = 20;
    s.lmIterations = 2;
    const FitResult r = fitAll(btf, s);
    expectGlMatchesCpu(btf, s.layout(), r.params);
  }
}

// A backend that returns gradients of the wrong sign, 100 times too large, for one
// texel: its line searches fail (ABNORMAL_TERMINATION_IN_LNSRCH; unscaled, the steps
// would shrink to rounding and count as converged, see LbfgsbTest), which the
// fitter must count, log and recover from at the best point seen, while the other
// texel fits normally.
class WrongGradientBackend final : public GradientBackend {
 public:
  explicit WrongGradientBackend(int texel) : texel_(texel) {}
  std::string name() const override { return "wrong"; }
  void bind(const Btf& btf) override { inner_.bind(btf); }
  void evaluate(const ParameterLayout& L, std::span<const EvalItem> items,
                BlockMask mask) override {
    inner_.evaluate(L, items, mask);
    for (const EvalItem& it : items)
      if (it.texel == texel_ && it.g)
        for (int i = 0; i < L.size(); ++i) it.g[i] *= -100.0;
  }
  void muSystems(const ParameterLayout& L, std::span<const MuSystemItem> items) override {
    inner_.muSystems(L, items);
  }

 private:
  CpuGradientBackend inner_;
  int texel_;
};

TEST(ExtremeCases, AbnormalLineSearchTerminationsAreLoggedAndRecovered) {
  Btf btf =
      makeBtf(2, Sampling::ubo2003(), [](int, const auto& l, const auto& v) -> Eigen::Vector3d {
        return 0.2 * l.z() * Eigen::Vector3d::Ones() +
               halfwayLobe(l, v, Eigen::Vector3d::UnitZ(), 30.0);
      });
  FitSettings s = quickSettings(2);
  s.muSolve = MuSolve::Lbfgsb;  // so every block goes through L-BFGS-B
  s.lmIterations = 0;
  // Evaluation caps (3 per iteration + 10) above the two failed line searches
  // (20 evaluations each, the second after a restart) that end a solve abnormally.
  s.blockIterations = 40;
  // Each abnormal end is logged (at debug level, one line per texel and block).
  std::mutex m;
  std::vector<std::string> messages;
  const log::Level previous = log::level();
  log::setLevel(log::Level::Debug);
  log::setSink([&](log::Level, const std::string& text) {
    std::lock_guard lock(m);
    messages.push_back(text);
  });
  WrongGradientBackend backend(1);
  TexelFitter fitter(backend, btf, s);
  std::vector<double> params;
  const FitOutcome outcome = fitter.fit(allTexels(btf), params);
  log::setSink(nullptr);
  log::setLevel(previous);
  EXPECT_GT(outcome.abnormal, 0);
  auto loggedFor = [&](int t) {
    const std::string key = "texel " + std::to_string(t) + ": L-BFGS-B stopped";
    return std::count_if(messages.begin(), messages.end(),
                         [&](const std::string& w) { return w.find(key) != std::string::npos; });
  };
  EXPECT_GT(loggedFor(1), 0) << "the texel with wrong gradients never ended abnormally: "
                             << (messages.empty() ? std::string("no messages") : messages.front());
  // Each abnormal end is logged once (the healthy texel may have its own).
  EXPECT_EQ(loggedFor(0) + loggedFor(1), outcome.abnormal);
  const auto errors = fitter.errors(allTexels(btf), params);
  expectFitIsSane(btf, s, fitter, params, errors);
  // The healthy texel is unaffected by its neighbour's failures.
  const FitResult healthy = fitAll(btf, s);
  EXPECT_NEAR(errors[0], healthy.errors[0], 1e-9 * fitter.norm2()[0]);
}

}  // namespace
}  // namespace lobe::numerics
