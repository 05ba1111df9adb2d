#pragma once
// Shared fixtures for the model tests: small random samplings that include
// grazing and retro-reflective pairs, and random parameter vectors.

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/btf/Sampling.h"
#include "lobe/model/ParameterLayout.h"

namespace lobe::testing {

// nL x nV directions with random azimuths and thetas in [0, maxThetaDeg]; the
// first light equals the first view so alpha = (1, -1) hits u = 0 exactly.
inline Sampling randomSampling(int nL, int nV, double maxThetaDeg, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> theta(0.0, maxThetaDeg), phi(0.0, 360.0);
  std::vector<Direction> lights, views;
  for (int i = 0; i < nL; ++i) lights.push_back(Direction::fromDegrees(theta(rng), phi(rng)));
  for (int i = 0; i < nV; ++i) views.push_back(Direction::fromDegrees(theta(rng), phi(rng)));
  if (nL > 1) lights[1] = Direction::fromDegrees(maxThetaDeg, 10.0);  // grazing
  views[0] = lights[0];
  return Sampling(lights, views);
}

// Parameters: mu in [-1, 1], centres of random length (0.5..2), bandwidths in
// [lambdaMin, lambdaMax], alphas in [-1, 1].
inline std::vector<double> randomParameters(const ParameterLayout& L, std::uint64_t seed,
                                            double lambdaMin = 0.5, double lambdaMax = 20.0) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), len(0.5, 2.0), lam(lambdaMin, lambdaMax);
  std::normal_distribution<double> gauss;
  std::vector<double> x(L.size());
  for (int j = 0; j < L.J; ++j) {
    for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = u(rng);
    for (int n = 0; n < L.Np; ++n) {
      double v[3] = {gauss(rng), gauss(rng), std::abs(gauss(rng)) + 0.3};
      const double s = len(rng) / std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
      for (int a = 0; a < 3; ++a) x[L.xi(j, n) + a] = v[a] * s;
      x[L.lambda(j, n)] = lam(rng);
    }
  }
  for (int n = 0; n < L.Np; ++n)
    for (int i = 0; i < 2; ++i) x[L.alpha(n, i)] = u(rng);
  return x;
}

inline Btf randomBtf(int texels, Sampling sampling, std::uint64_t seed) {
  Btf btf(texels, 1, std::move(sampling));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (float& v : btf.data()) v = u(rng);
  return btf;
}

}  // namespace lobe::testing
