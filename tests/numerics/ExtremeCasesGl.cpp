// CPU == GL for the numerics suite: f and every gradient component of the GL
// compute backend, and of the float CPU backend, against the double reference
// (model::objective) at the fitted and extreme parameters of each case.
//
// The criterion: the GL backend is no worse than 10x the CPU float kernel's error
// against the reference (tests/core bounds that one), or within the float floor
// below, whichever is larger. At a fitted optimum the gradient is all cancellation
// and the CPU kernel is sometimes exact by luck, so the floor is what float can
// promise there: each model value rho^_k carries a relative error eps of
// (3 + 2 Lambda) ulp (GLSL's exp() is specified to (3 + 2|x|) ulp, and the exponent
// reaches Lambda = max_j sum_n |lambda_jn|), so with r = rho^ - rho and H the
// Gauss-Newton diagonal (sum_k w (d rho^_k / dp)^2, in double):
//   |df| <= 2 eps sqrt(f N) + eps^2 N,  N = (sqrt(n2) + sqrt(f))^2 >= sum_k w rho^_k^2
//   |dg_p| <= 2 eps sqrt(H_pp) (sqrt(N) + sqrt(f))
// (Cauchy-Schwarz on the sums of dr dRho/dp and r d(dRho/dp)), times 4 for the
// summation's own rounding.

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "ExtremeCases.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/GaussNewtonSystem.h"
#include "lobe/gpu/GlGradientBackend.h"
#include "lobe/model/SrbfReference.h"

namespace lobe::numerics {

namespace {

gpu::GlGradientBackend& glBackend() {
  // Created on the test's (main) thread, which owns its context.
  static std::unique_ptr<gpu::GlGradientBackend> backend =
      std::make_unique<gpu::GlGradientBackend>();
  return *backend;
}

struct Evaluation {
  std::vector<double> f, g;  // per texel; g texel-major
};

Evaluation evaluateAll(GradientBackend& backend, const Btf& btf, const ParameterLayout& L,
                       const std::vector<double>& params) {
  backend.bind(btf);
  const int T = btf.texelCount();
  Evaluation e{std::vector<double>(T), std::vector<double>(std::size_t(T) * L.size())};
  std::vector<EvalItem> items(T);
  for (int t = 0; t < T; ++t)
    items[t] = {t, params.data() + std::size_t(t) * L.size(), &e.f[t],
                e.g.data() + std::size_t(t) * L.size()};
  backend.evaluate(L, items, BlockMask::all());
  return e;
}

}  // namespace

void expectGlMatchesCpu(const Btf& btf, const ParameterLayout& L,
                        const std::vector<double>& params) {
  CpuGradientBackend cpu;
  const Evaluation c = evaluateAll(cpu, btf, L, params);
  const Evaluation g = evaluateAll(glBackend(), btf, L, params);
  std::vector<double> grad(L.size());
  std::vector<int> every(L.size());
  for (int i = 0; i < L.size(); ++i) every[i] = i;
  for (int t = 0; t < btf.texelCount(); ++t) {
    const double* x = params.data() + std::size_t(t) * L.size();
    const double f = model::objective(L, x, btf.sampling(), btf.abrdf(t), grad.data());
    Eigen::MatrixXd H;
    Eigen::VectorXd unused;
    gaussNewtonSystem(btf, t, L, x, every, H, unused);
    double Lambda = 0.0, n2 = 0.0;
    for (int j = 0; j < L.J; ++j) {
      double sum = 0.0;
      for (int n = 0; n < L.Np; ++n) sum += std::abs(x[L.lambda(j, n)]);
      Lambda = std::max(Lambda, sum);
    }
    for (int k = 0; k < btf.pairCount(); ++k)
      for (int ch = 0; ch < 3; ++ch)
        n2 += double(btf.sampling().weight(k)) * double(btf.at(t, k, ch)) * btf.at(t, k, ch);
    const double eps = (3.0 + 2.0 * Lambda) * 0x1p-24;
    const double N = std::pow(std::sqrt(n2) + std::sqrt(f), 2);
    const double floorF = 4.0 * (2.0 * eps * std::sqrt(f * N) + eps * eps * N);
    ASSERT_TRUE(std::isfinite(g.f[t])) << "texel " << t;
    EXPECT_LE(std::abs(g.f[t] - f), std::max(10.0 * std::abs(c.f[t] - f), floorF) + 1e-30)
        << "texel " << t << ": f gl " << g.f[t] << " cpu " << c.f[t] << " reference " << f;
    for (const Block b : {Block::Mu, Block::Xi, Block::Lambda, Block::Alpha}) {
      for (int i = L.offset(b); i < L.offset(b) + L.blockSize(b); ++i) {
        const double gg = g.g[std::size_t(t) * L.size() + i];
        ASSERT_TRUE(std::isfinite(gg)) << "texel " << t << " component " << i;
        const double errGl = std::abs(gg - grad[i]);
        const double errCpu = std::abs(c.g[std::size_t(t) * L.size() + i] - grad[i]);
        const double floorG =
            4.0 * 2.0 * eps * std::sqrt(std::max(H(i, i), 0.0)) * (std::sqrt(N) + std::sqrt(f));
        EXPECT_LE(errGl, std::max(10.0 * errCpu, floorG) + 1e-30)
            << "texel " << t << " block " << int(b) << " component " << i << ": gl " << gg
            << ", cpu " << c.g[std::size_t(t) * L.size() + i] << ", reference " << grad[i]
            << ", float floor " << floorG;
      }
    }
  }
}

}  // namespace lobe::numerics
