// Optimiser-quality check: a plain joint L-BFGS-B over all parameters, from
// several random starts, on a few texels of the embedded default sample, must
// not beat our fit (section 6.1 guess, alternation, joint, LM polish, default
// settings) by more than 10 percent in SE ratio. A better independent result
// would mean our initial guess or alternation leaves error on the table.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/optim/Lbfgsb.h"
#include "lobe/synth/MaterialGenerator.h"

namespace lobe {
namespace {

// Random start: mu in [0, b_max / J], centres uniform on the upper hemisphere,
// bandwidths in [0, 32], alphas in [-1, 1]^2.
std::vector<double> randomStart(const ParameterLayout& L, double bMax, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0), sym(-1.0, 1.0);
  std::vector<double> x(L.size());
  for (int j = 0; j < L.J; ++j) {
    for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = u01(rng) * bMax / L.J;
    for (int n = 0; n < L.Np; ++n) {
      const double z = u01(rng), phi = 2.0 * M_PI * u01(rng), s = std::sqrt(1.0 - z * z);
      x[L.xi(j, n)] = s * std::cos(phi);
      x[L.xi(j, n) + 1] = s * std::sin(phi);
      x[L.xi(j, n) + 2] = z;
      x[L.lambda(j, n)] = 32.0 * u01(rng);
    }
  }
  for (int i = L.alphaOffset(); i < L.size(); ++i) x[i] = sym(rng);
  return x;
}

TEST(IndependentFit, PlainJointLbfgsbFromRandomStartsDoesNotBeatOurs) {
  const Btf full = synth::generate({});  // the embedded default, 32x32
  // Four texels spread over the sample, copied into a small BTF.
  const int picks[] = {0, 341, 682, 1023};
  Btf btf(4, 1, full.sampling());
  for (int i = 0; i < 4; ++i)
    std::copy(full.abrdf(picks[i]), full.abrdf(picks[i]) + full.stride(), btf.abrdf(i));

  FitSettings settings;  // the defaults of `lobe fit`: J = 8, Np = 3, optimized
  const ParameterLayout L = settings.layout();
  CpuGradientBackend ours;
  TexelFitter fitter(ours, btf, settings);
  const std::vector<int> texels = {0, 1, 2, 3};
  std::vector<double> params;
  fitter.fit(texels, params);
  const std::vector<double> ourE = fitter.errors(texels, params);

  CpuGradientBackend backend(Precision::Double);
  backend.bind(btf);
  const double bMax = fitter.bMax();
  std::vector<double> lo(L.size()), hi(L.size());
  for (int i = 0; i < L.size(); ++i) {
    lo[i] = i < L.xiOffset()       ? -bMax
            : i < L.lambdaOffset() ? -2.0
            : i < L.alphaOffset()  ? -32.0
                                   : -1.0;
    hi[i] = -lo[i];
  }
  std::mt19937_64 rng(2024);
  double ourSum = 0.0, theirSum = 0.0, ref = 0.0;
  for (int t = 0; t < 4; ++t) {
    double norm2 = 0.0;
    for (std::size_t k = 0; k < btf.stride(); ++k)
      norm2 += double(btf.abrdf(t)[k]) * btf.abrdf(t)[k];
    double best = std::numeric_limits<double>::infinity();
    for (int start = 0; start < 4; ++start) {
      optim::LbfgsbOptions o;
      o.m = 10;
      o.factr = 10.0;
      o.pgtol = 0.0;
      o.maxIterations = 1500;
      o.maxEvaluations = 3000;
      optim::Lbfgsb opt(L.size(), o);
      opt.setBounds(lo.data(), hi.data());
      const std::vector<double> x0 = randomStart(L, bMax, rng);
      auto state = opt.start(x0.data());
      std::vector<double> g(L.size());
      while (state == optim::LbfgsbState::Evaluate) {
        double f = 0.0;
        EvalItem item{t, opt.x(), &f, g.data()};
        backend.evaluate(L, {&item, 1}, BlockMask::all());
        for (double& v : g) v /= norm2;
        state = opt.answer(f / norm2, g.data());
      }
      best = std::min(best, opt.bestF() * norm2);
    }
    std::printf("texel %d: ours %.4f %%, independent best of 4 starts %.4f %%\n", picks[t],
                100.0 * ourE[t] / norm2, 100.0 * best / norm2);
    ourSum += ourE[t];
    theirSum += best;
    ref += norm2;
  }
  std::printf("SE ratio over the 4 texels: ours %.4f %%, independent %.4f %%\n",
              100.0 * ourSum / ref, 100.0 * theirSum / ref);
  EXPECT_LE(ourSum, 1.10 * theirSum);
}

}  // namespace
}  // namespace lobe
