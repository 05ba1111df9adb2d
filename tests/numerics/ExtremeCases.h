#pragma once
// Shared pieces of the numerics suite: BTFs built from a function of (texel, l, v),
// the sanity checks every extreme case makes, and the CPU == GL comparison.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <type_traits>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/fit/FitSettings.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/model/SrbfReference.h"

namespace lobe::numerics {

inline std::vector<int> allTexels(const Btf& btf) {
  std::vector<int> t(btf.texelCount());
  std::iota(t.begin(), t.end(), 0);
  return t;
}

// texels x 1 texels; f(texel, l, v) -> RGB at every measured pair. f must return
// an Eigen::Vector3d, not an expression: an expression would refer to temporaries
// of f that no longer exist.
template <class F>
Btf makeBtf(int texels, Sampling sampling, F f) {
  Btf btf(texels, 1, std::move(sampling));
  for (int t = 0; t < texels; ++t)
    for (int k = 0; k < btf.pairCount(); ++k) {
      static_assert(
          std::is_same_v<decltype(f(t, btf.sampling().light(k).w, btf.sampling().view(k).w)),
                         Eigen::Vector3d>);
      const Eigen::Vector3d rho = f(t, btf.sampling().light(k).w, btf.sampling().view(k).w);
      for (int c = 0; c < 3; ++c) btf.at(t, k, c) = float(rho[c]);
    }
  return btf;
}

// No NaN or Inf; every parameter inside its section 7.2 bound; E_err finite and
// no worse than the zero model's; rho^ at the measured pairs within a small
// multiple of the input's largest value (a fit may overshoot between lobes,
// but never by orders of magnitude).
inline void expectFitIsSane(const Btf& btf, const FitSettings& s, const TexelFitter& fitter,
                            const std::vector<double>& params, const std::vector<double>& errors) {
  const ParameterLayout L = s.layout();
  ASSERT_EQ(params.size(), std::size_t(btf.texelCount()) * std::size_t(L.size()));
  std::vector<double> lower(L.size()), upper(L.size());
  fitter.bounds(L, 0, L.size(), lower.data(), upper.data());
  double inputMax = 0.0;
  for (float v : btf.data()) inputMax = std::max(inputMax, double(std::abs(v)));
  for (int t = 0; t < btf.texelCount(); ++t) {
    const double* x = params.data() + std::size_t(t) * L.size();
    for (int i = 0; i < L.size(); ++i) {
      ASSERT_TRUE(std::isfinite(x[i])) << "texel " << t << " parameter " << i;
      EXPECT_GE(x[i], lower[i] - 1e-9 * (1.0 + std::abs(lower[i]))) << "texel " << t << " " << i;
      EXPECT_LE(x[i], upper[i] + 1e-9 * (1.0 + std::abs(upper[i]))) << "texel " << t << " " << i;
    }
    ASSERT_TRUE(std::isfinite(errors[t])) << "texel " << t;
    EXPECT_LE(errors[t], fitter.norm2()[t] * (1.0 + 1e-6) + 1e-30) << "texel " << t;
    double modelMax = 0.0;
    for (int k = 0; k < btf.pairCount(); k += 7)
      modelMax = std::max(modelMax,
                          model::evaluate(L, x, btf.sampling().light(k).w, btf.sampling().view(k).w)
                              .cwiseAbs()
                              .maxCoeff());
    ASSERT_TRUE(std::isfinite(modelMax)) << "texel " << t;
    EXPECT_LE(modelMax, 10.0 * inputMax + 1e-30) << "texel " << t;
  }
}

// f and every gradient component of the GL backend equal the CPU backend's for
// every texel of btf at params (ExtremeCasesGl.cpp; the tolerance is explained there).
void expectGlMatchesCpu(const Btf& btf, const ParameterLayout& L,
                        const std::vector<double>& params);

}  // namespace lobe::numerics
