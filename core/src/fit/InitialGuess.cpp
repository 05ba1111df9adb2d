#include "lobe/fit/InitialGuess.h"

#include <random>

#include "InitialGuessStrategies.h"

namespace lobe {

Eigen::MatrixXd targetOf(const Btf& btf, int texel) {
  const int K = btf.pairCount();
  Eigen::MatrixXd target(K, 3);
  const float* rho = btf.abrdf(texel);
  for (int k = 0; k < K; ++k)
    for (int c = 0; c < 3; ++c) target(k, c) = rho[3 * k + c];
  return target;
}

std::vector<double> initialAlphas(int Np, std::uint64_t seed, int restart) {
  // Section 6.1: halfway, light, view; the remainder random in [-1, 1].
  const double fixed[3][2] = {{1.0, 1.0}, {1.0, 0.0}, {0.0, 1.0}};
  std::vector<double> a(2 * Np);
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + std::uint64_t(restart) + 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < Np; ++n) {
    for (int i = 0; i < 2; ++i) a[2 * n + i] = n < 3 ? fixed[n][i] : u(rng);
  }
  return a;
}

void initialGuess(const Btf& btf, int texel, const FitSettings& settings,
                  const std::vector<double>& alphas, double bMax, double* x) {
  switch (settings.initialGuess) {
    case InitialGuessMethod::Greedy:
      greedyInitialGuess(btf, texel, settings, alphas, bMax, x);
      return;
    case InitialGuessMethod::Paper:
      paperInitialGuess(btf, texel, settings, alphas, bMax, x);
      return;
  }
}

}  // namespace lobe
