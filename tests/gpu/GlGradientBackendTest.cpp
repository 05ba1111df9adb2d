// The GL compute GradientBackend against the double reference (model::objective)
// and the float CPU backend, in f and every gradient component, on random and
// extreme parameter sets, with every kind of mask; the mu normal equations; batch
// splitting and paging; the owner-thread check; and a whole batched TexelFitter fit.
// These tests never skip: no GL 4.3 context is a failure.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "../core/ModelTestUtil.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/gpu/GlGradientBackend.h"
#include "lobe/model/ModelConstants.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/synth/MaterialGenerator.h"

namespace lobe::gpu {
namespace {

using lobe::testing::randomBtf;
using lobe::testing::randomParameters;
using lobe::testing::randomSampling;

GlContext& context() {
  static std::unique_ptr<GlContext> ctx = GlContext::createHeadless();
  ctx->makeCurrent();  // other test files of this binary make their own contexts current
  return *ctx;
}

// Lambda = max_j sum_n |lambda_jn|.
double lambdaSum(const ParameterLayout& L, const std::vector<double>& x) {
  double Lambda = 0.0;
  for (int j = 0; j < L.J; ++j) {
    double s = 0.0;
    for (int n = 0; n < L.Np; ++n) s += std::abs(x[L.lambda(j, n)]);
    Lambda = std::max(Lambda, s);
  }
  return Lambda;
}

// Workgroup sizes to run the numerical tests with: the device's choice (one SIMD
// vector on llvmpipe, whose threads then add 55 of the 437 samples below, with a
// flush of the float partials into the double totals), a GPU's 256 (fewer samples
// than threads at the end of the loop), and an odd 37. The other sizes run the
// layouts of at most 24 centres only: llvmpipe takes half a minute to compile the
// J = 32 programs, once per workgroup size.
std::vector<GlGradientLimits> threadVariants() {
  std::vector<GlGradientLimits> out(3);
  out[1].threadsPerItem = 256;
  out[2].threadsPerItem = 37;
  return out;
}

bool runsWith(const GlGradientLimits& limits, const ParameterLayout& L) {
  return limits.threadsPerItem == 0 || L.J * L.Np <= 24;
}

std::string describe(const GlGradientBackend& backend) {
  return std::to_string(backend.threadsPerItem()) + " threads per item";
}

// The tolerance is a fraction `tol` of M_i, the magnitude of the per-sample terms
// that make up component i, taken before any cancellation inside a term (below).
//
// Float error of one term: the exponent e = sum_n lambda_n (psi_n . xiHat_n - 1) of
// Eq. (4) carries about 4 unit roundoffs u = 2^-24 of each psi_n . xiHat_n (rounded
// directions, alphas and centres, the dot product), scaled by |lambda_n|: 4 Lambda u
// absolute, with Lambda = max_j sum_n |lambda_jn|. exp turns that into a relative error
// of G and adds |e| u <= 2 Lambda u of its own (exp(x) = exp2(x log2 e) rounds its
// argument); the products and exp's last bits add about 10 u. So a term is exact to
// u (6 Lambda + 10). A GPU thread then adds at most 32 terms in float before its
// double totals take over (at most 32 u of the sum of their |terms|); the CPU kernel
// adds 16 per lane. Hence tol = u (6 Lambda + 42). Measured on llvmpipe: at most
// 0.2 tol. A wrong factor, sign or missing term errs by O(1) of the value and fails
// (a 0.1 % change of the alpha terms does) wherever the value is not itself a
// cancellation of far larger terms.
double floatTolerance(const ParameterLayout& L, const std::vector<double>& x) {
  return 0x1p-24 * (6.0 * std::max(lambdaSum(L, x), 1.0) + 42.0);
}

// E_err and its gradient from the double reference (model::objective), and the
// magnitudes M_i, per sample k, in double:
//   G_j     the lobe value, plus an underflow allowance: the GL shaders set G below
//           e^-40 = 4.2e-18 to 0 (fit/texel.glsl says why) and the CPU kernel floors
//           it at e^-87, so M carries e^-40 / tol per lobe (and every term carries
//           2^-126 / tol, for a product flushed to zero below 2^-126);
//   R_c     = w (sum_j |mu_jc| G_j + |rho_c|), for r_c = w (rho^_c - rho_c);
//   f:      sum_c w (sum_j |mu_jc| G_j + |rho_c|)^2;
//   mu_jc:  2 R_c G_j;
//   E_j     = 2 sum_c R_c |mu_jc| G_j, for dE/d(exponent_j) (0 above the cap);
//   lambda: E_j (|psi_n . xiHat_jn - 1| + 1 / Lambda): the difference psi . xiHat - 1
//           has an absolute error of about 4 u, which the second part covers since
//           tol >= 6 Lambda u;
//   xi:     E_j lambda_jn |psi_n| / |xi_jn| (the unprojected S terms);
//   alpha:  2 |dpsi/du| sum_j E_j |lambda_jn| (|l| or |v| = 1): dE/du = (q - psi (q . psi)) / s,
//           which cancels exactly for alpha = (1, 0) or (0, 1), where psi is l or v.
struct Reference {
  double f = 0.0, fMagnitude = 0.0;
  std::vector<double> g, magnitude;
  std::vector<double> AMagnitude, BMagnitude;  // of the mu system: sum w G_j G_jj, w G_j |rho_c|
};

Reference reference(const ParameterLayout& L, const std::vector<double>& x, const Btf& btf,
                    int texel) {
  const Sampling& S = btf.sampling();
  const int J = L.J, Np = L.Np;
  Reference r;
  r.g.assign(L.size(), 0.0);
  r.magnitude.assign(L.size(), 0.0);
  r.AMagnitude.assign(std::size_t(J) * J, 0.0);
  r.BMagnitude.assign(std::size_t(J) * 3, 0.0);
  r.f = model::objective(L, x.data(), S, btf.abrdf(texel), r.g.data());
  const double tol = floatTolerance(L, x);
  const double Lambda = std::max(lambdaSum(L, x), 1.0);
  const double allowance = std::exp(-40.0) / tol, tiny = 0x1p-126 / tol;
  const std::size_t nJ = std::size_t(J), nP = std::size_t(Np);
  std::vector<double> G(nJ), E(nJ), norm(nJ * nP), invS(nP);
  std::vector<Eigen::Vector3d> xh(nJ * nP), psi(nP);
  for (int jn = 0; jn < J * Np; ++jn) {
    const Eigen::Vector3d xi(x[L.xiOffset() + 3 * jn], x[L.xiOffset() + 3 * jn + 1],
                             x[L.xiOffset() + 3 * jn + 2]);
    norm[std::size_t(jn)] = std::max(xi.norm(), model::kCentreNormMin);
    xh[std::size_t(jn)] = xi / norm[std::size_t(jn)];
  }
  for (int k = 0; k < S.pairCount(); ++k) {
    const Eigen::Vector3d& l = S.light(k).w;
    const Eigen::Vector3d& v = S.view(k).w;
    const double w = S.weight(k);
    const float* rho = btf.abrdf(texel) + 3 * k;
    for (int n = 0; n < Np; ++n) {
      const Eigen::Vector3d u = x[L.alpha(n, 0)] * l + x[L.alpha(n, 1)] * v;
      invS[std::size_t(n)] =
          1.0 / std::sqrt(u.squaredNorm() + model::kPsiEpsilon * model::kPsiEpsilon);
      psi[std::size_t(n)] = u * invS[std::size_t(n)];
    }
    std::vector<bool> live(nJ);
    for (int j = 0; j < J; ++j) {
      double e = 0.0;
      for (int n = 0; n < Np; ++n)
        e += x[L.lambda(j, n)] * (psi[std::size_t(n)].dot(xh[std::size_t(j * Np + n)]) - 1.0);
      live[std::size_t(j)] = e <= model::kExponentMax;
      G[std::size_t(j)] = std::exp(std::min(e, model::kExponentMax)) + allowance;
    }
    double R[3];
    for (int c = 0; c < 3; ++c) {
      double a = std::abs(double(rho[c]));
      for (int j = 0; j < J; ++j) a += std::abs(x[L.mu(j, c)]) * G[std::size_t(j)];
      r.fMagnitude += w * a * a + tiny;
      R[c] = w * a;
    }
    for (int j = 0; j < J; ++j) {
      E[std::size_t(j)] = 0.0;
      for (int c = 0; c < 3; ++c) {
        r.magnitude[L.mu(j, c)] += 2.0 * R[c] * G[std::size_t(j)] + tiny;
        E[std::size_t(j)] += 2.0 * R[c] * std::abs(x[L.mu(j, c)]) * G[std::size_t(j)];
        r.BMagnitude[std::size_t(j) * 3 + c] +=
            w * G[std::size_t(j)] * std::abs(double(rho[c])) + tiny;
      }
      if (!live[std::size_t(j)]) E[std::size_t(j)] = 0.0;
      for (int jj = 0; jj < J; ++jj)
        r.AMagnitude[std::size_t(j) * J + jj] += w * G[std::size_t(j)] * G[std::size_t(jj)] + tiny;
    }
    for (int j = 0; j < J; ++j)
      for (int n = 0; n < Np; ++n) {
        const std::size_t jn = std::size_t(j * Np + n);
        const double d = psi[std::size_t(n)].dot(xh[jn]);
        r.magnitude[L.lambda(j, n)] +=
            E[std::size_t(j)] * (std::abs(d - 1.0) + 1.0 / Lambda) + tiny;
        const double xiTerm =
            E[std::size_t(j)] * std::abs(x[L.lambda(j, n)]) * psi[std::size_t(n)].norm() / norm[jn];
        for (int a = 0; a < 3; ++a) r.magnitude[L.xi(j, n) + a] += xiTerm + tiny;
      }
    for (int n = 0; n < Np; ++n) {
      double Q = 0.0;
      for (int j = 0; j < J; ++j) Q += E[std::size_t(j)] * std::abs(x[L.lambda(j, n)]);
      for (int i = 0; i < 2; ++i)
        r.magnitude[L.alpha(n, i)] += 2.0 * invS[std::size_t(n)] * Q + tiny;
    }
  }
  return r;
}

const char* blockName(const ParameterLayout& L, int i) {
  if (i < L.xiOffset()) return "mu";
  if (i < L.lambdaOffset()) return "xi";
  if (i < L.alphaOffset()) return "lambda";
  return "alpha";
}

// f and g (the requested blocks) within `tol` of the reference.
void expectNear(const ParameterLayout& L, const Reference& ref, double f, const double* g,
                BlockMask mask, double tol, const std::string& what) {
  EXPECT_LE(std::abs(f - ref.f), tol * ref.fMagnitude)
      << what << ": f " << f << " vs " << ref.f << " (magnitude " << ref.fMagnitude << ")";
  if (!g) return;
  for (Block b : {Block::Mu, Block::Xi, Block::Lambda, Block::Alpha}) {
    if (!mask.has(b)) continue;
    for (int i = L.offset(b); i < L.offset(b) + L.blockSize(b); ++i)
      EXPECT_LE(std::abs(g[i] - ref.g[i]), tol * ref.magnitude[i])
          << what << ": " << blockName(L, i) << " component " << i << ": " << g[i] << " vs "
          << ref.g[i] << " (magnitude " << ref.magnitude[i] << ")";
  }
}

// One BTF and one parameter vector per texel.
struct Case {
  std::string name;
  ParameterLayout L;
  Btf btf;
  std::vector<std::vector<double>> x;
};

Case randomCase(std::string name, ParameterLayout L, Sampling sampling, int texels,
                std::uint64_t seed, double lambdaMin, double lambdaMax) {
  Case c{std::move(name), L, randomBtf(texels, std::move(sampling), seed), {}};
  for (int t = 0; t < texels; ++t)
    c.x.push_back(randomParameters(L, seed * 100 + t, lambdaMin, lambdaMax));
  return c;
}

std::vector<Case> cases() {
  std::vector<Case> out;
  // 437 pairs: six whole tiles of 64 and a partial one.
  const Sampling mixed = randomSampling(23, 19, 85.0, 41);
  out.push_back(randomCase("random J=8 Np=3", {8, 3}, mixed, 4, 1, -8.0, 32.0));
  {
    Case& c = out.back();  // a degenerate alpha pair and a bandwidth at the bound
    c.x[3][c.L.alpha(0, 0)] = 1.0;
    c.x[3][c.L.alpha(0, 1)] = -1.0;
    c.x[3][c.L.lambda(2, 1)] = 32.0;
  }
  out.push_back(randomCase("J=1 Np=1", {1, 1}, mixed, 2, 2, 0.5, 20.0));
  out.push_back(randomCase("J=32 Np=3", {32, 3}, mixed, 2, 3, -4.0, 32.0));
  out.push_back(randomCase("J=2 Np=6", {2, 6}, randomSampling(5, 5, 70.0, 7), 2, 4, 0.2, 2.0));
  out.push_back(randomCase("J=4 Np=8", {4, 8}, mixed, 1, 5, 0.5, 16.0));
  {
    // Section 7.2 bandwidth bounds: +32 on one lobe; -32 on a variate whose centre
    // is the normal, so the exponent stays below the cap (as in SrbfGradientTest).
    Case c =
        randomCase("bandwidths at +-32", {2, 3}, randomSampling(6, 6, 85.0, 11), 1, 11, 0.5, 20.0);
    const ParameterLayout& L = c.L;
    auto& x = c.x[0];
    for (int n = 0; n < L.Np; ++n) x[L.lambda(0, n)] = 32.0;
    x[L.lambda(1, 0)] = -32.0;
    x[L.lambda(1, 1)] = 0.0;
    x[L.lambda(1, 2)] = 1.0;
    for (int a = 0; a < 3; ++a) x[L.xi(1, 0) + a] = a == 2 ? 1.0 : 0.0;
    out.push_back(std::move(c));
  }
  {
    std::vector<Direction> dirs;  // every direction 89 degrees from the normal
    for (int i = 0; i < 6; ++i) dirs.push_back(Direction::fromDegrees(89.0, 60.0 * i + 7.0));
    out.push_back(randomCase("grazing 89 deg", {3, 3}, Sampling(dirs, dirs), 1, 21, 0.5, 4.0));
  }
  {
    // alpha_1 l + alpha_2 v near zero: (1, -1) at l = v (an exact zero at pair 0), a
    // tiny pair, and (0.5, 0.5).
    Case c =
        randomCase("degenerate Eq. (12)", {2, 3}, randomSampling(5, 5, 60.0, 31), 1, 31, 0.5, 4.0);
    auto& x = c.x[0];
    x[c.L.alpha(0, 0)] = 1.0;
    x[c.L.alpha(0, 1)] = -1.0;
    x[c.L.alpha(1, 0)] = 2e-3;
    x[c.L.alpha(1, 1)] = -1e-3;
    x[c.L.alpha(2, 0)] = 0.5;
    x[c.L.alpha(2, 1)] = 0.5;
    out.push_back(std::move(c));
  }
  {
    // Capped exponents with mu = 1e6 (every exponent far above kExponentMax: the lobe
    // is exp(20) everywhere, its xi, lambda and alpha gradients exactly zero), and a
    // texel with one capped lobe of mu 1e3 among live ones.
    Case c = randomCase("capped, mu up to 1e6", {4, 3}, mixed, 2, 51, 0.5, 20.0);
    const ParameterLayout& L = c.L;
    for (int t = 0; t < 2; ++t) {
      auto& x = c.x[std::size_t(t)];
      for (int j = 0; j < (t == 0 ? L.J : 1); ++j) {
        for (int ch = 0; ch < 3; ++ch) x[L.mu(j, ch)] = t == 0 ? 1e6 : 1e3;
        for (int n = 0; n < L.Np; ++n) {
          for (int a = 0; a < 3; ++a) x[L.xi(j, n) + a] = a == 2 ? -1.0 : 0.0;
          x[L.lambda(j, n)] = -32.0;
        }
      }
      for (int n = 0; n < L.Np; ++n) {  // psi = l, v, l: the exponent is >= 96 (1 + z) > 20
        x[L.alpha(n, 0)] = n == 1 ? 0.0 : 1.0;
        x[L.alpha(n, 1)] = n == 1 ? 1.0 : 0.0;
      }
    }
    out.push_back(std::move(c));
  }
  return out;
}

std::vector<EvalItem> itemsFor(const Case& c, std::vector<double>& f, std::vector<double>& g) {
  const int T = c.btf.texelCount();
  f.assign(std::size_t(T), 0.0);
  g.assign(std::size_t(T) * c.L.size(), 0.0);
  std::vector<EvalItem> items;
  for (int t = 0; t < T; ++t)
    items.push_back({t, c.x[std::size_t(t)].data(), &f[std::size_t(t)],
                     g.data() + std::size_t(t) * c.L.size()});
  return items;
}

TEST(GlGradientBackend, IsNamedGlAndChecksItsThread) {
  GlGradientBackend backend(context());
  EXPECT_EQ(backend.name(), "gl");
  EXPECT_FALSE(backend.context().renderer().empty());
  const Case c = randomCase("thread", {2, 3}, randomSampling(4, 4, 60.0, 3), 1, 3, 0.5, 8.0);
  backend.bind(c.btf);
  double f = 0.0;
  EvalItem item{0, c.x[0].data(), &f, nullptr};
  bool threw = false;
  std::thread other([&] {
    try {
      backend.evaluate(c.L, {&item, 1}, BlockMask{});
    } catch (const GpuError&) {
      threw = true;
    }
  });
  other.join();
  EXPECT_TRUE(threw) << "evaluate from a thread that does not own the context";
}

// Every case, the whole batch in one call with every block: GL against the double
// reference and against the float CPU backend.
TEST(GlGradientBackend, MatchesReferenceAndCpuInEveryComponent) {
  CpuGradientBackend cpu;
  for (const GlGradientLimits& limits : threadVariants())
    for (const Case& c : cases()) {
      if (!runsWith(limits, c.L)) continue;
      GlGradientBackend gl(context(), limits);
      SCOPED_TRACE(c.name + ", " + describe(gl));
      gl.bind(c.btf);
      cpu.bind(c.btf);
      std::vector<double> fGl, gGl, fCpu, gCpu;
      const auto itemsGl = itemsFor(c, fGl, gGl);
      const auto itemsCpu = itemsFor(c, fCpu, gCpu);
      gl.evaluate(c.L, itemsGl, BlockMask::all());
      cpu.evaluate(c.L, itemsCpu, BlockMask::all());
      for (int t = 0; t < c.btf.texelCount(); ++t) {
        const auto& x = c.x[std::size_t(t)];
        const Reference ref = reference(c.L, x, c.btf, t);
        const double tol = floatTolerance(c.L, x);
        const std::string where = c.name + ", texel " + std::to_string(t);
        const double* g = gGl.data() + std::size_t(t) * c.L.size();
        expectNear(c.L, ref, fGl[std::size_t(t)], g, BlockMask::all(), tol, where + " (reference)");
        // Against the CPU float kernel: both carry the error bounded above.
        Reference cpuAsRef = ref;
        cpuAsRef.f = fCpu[std::size_t(t)];
        cpuAsRef.g.assign(gCpu.begin() + std::ptrdiff_t(std::size_t(t) * c.L.size()),
                          gCpu.begin() + std::ptrdiff_t(std::size_t(t + 1) * c.L.size()));
        expectNear(c.L, cpuAsRef, fGl[std::size_t(t)], g, BlockMask::all(), 2.0 * tol,
                   where + " (cpu)");
      }
    }
}

TEST(GlGradientBackend, CappedLobesHaveNoNonlinearGradient) {
  GlGradientBackend gl(context());
  std::vector<Case> all = cases();
  const Case& c = all.back();
  ASSERT_EQ(c.name, "capped, mu up to 1e6");
  gl.bind(c.btf);
  std::vector<double> f, g;
  const auto items = itemsFor(c, f, g);
  gl.evaluate(c.L, items, BlockMask::all());
  EXPECT_TRUE(std::isfinite(f[0]));
  EXPECT_GT(f[0], 0.0);
  for (int i = c.L.xiOffset(); i < c.L.size(); ++i) EXPECT_EQ(g[std::size_t(i)], 0.0) << i;
  for (int i = 0; i < c.L.xiOffset(); ++i) EXPECT_TRUE(std::isfinite(g[std::size_t(i)])) << i;
}

// Value only (g null, or an empty mask), each block alone, pairs and all: the
// requested blocks are right, the others untouched.
void expectMasksWriteOnlyTheirBlocks(const GlGradientLimits& limits) {
  GlGradientBackend gl(context(), limits);
  SCOPED_TRACE(describe(gl));
  const Case c = cases().front();
  const ParameterLayout& L = c.L;
  gl.bind(c.btf);
  const std::vector<BlockMask> masks = {
      BlockMask{},
      BlockMask::of(Block::Mu),
      BlockMask::of(Block::Xi),
      BlockMask::of(Block::Lambda),
      BlockMask::of(Block::Alpha),
      BlockMask::of(Block::Xi) | BlockMask::of(Block::Lambda) | BlockMask::of(Block::Alpha),
      BlockMask::of(Block::Mu) | BlockMask::of(Block::Alpha),
      BlockMask::all()};
  std::vector<Reference> refs;
  for (int t = 0; t < c.btf.texelCount(); ++t)
    refs.push_back(reference(L, c.x[std::size_t(t)], c.btf, t));
  constexpr double kUntouched = 123.0;
  for (const BlockMask mask : masks) {
    for (bool valueOnly : {false, true}) {
      const std::string what = "mask " + std::to_string(mask.bits) + (valueOnly ? ", g null" : "");
      std::vector<double> f(std::size_t(c.btf.texelCount()), 0.0);
      std::vector<double> g(std::size_t(c.btf.texelCount()) * L.size(), kUntouched);
      std::vector<EvalItem> items;
      for (int t = 0; t < c.btf.texelCount(); ++t)
        items.push_back({t, c.x[std::size_t(t)].data(), &f[std::size_t(t)],
                         valueOnly ? nullptr : g.data() + std::size_t(t) * L.size()});
      gl.evaluate(L, items, mask);
      for (int t = 0; t < c.btf.texelCount(); ++t) {
        const double* gt = g.data() + std::size_t(t) * L.size();
        const double tol = floatTolerance(L, c.x[std::size_t(t)]);
        expectNear(L, refs[std::size_t(t)], f[std::size_t(t)], valueOnly ? nullptr : gt, mask, tol,
                   what);
        for (int i = 0; i < L.size(); ++i) {
          bool requested = false;
          for (Block b : {Block::Mu, Block::Xi, Block::Lambda, Block::Alpha})
            requested |= mask.has(b) && i >= L.offset(b) && i < L.offset(b) + L.blockSize(b);
          if (!requested || valueOnly) {
            EXPECT_EQ(gt[i], kUntouched) << what << ", component " << i;
          }
        }
      }
    }
  }
}

TEST(GlGradientBackend, MasksWriteOnlyTheirBlocks) {
  for (const GlGradientLimits& limits : threadVariants()) expectMasksWriteOnlyTheirBlocks(limits);
}

// One call with value-only and gradient items mixed, split over pages of two texels
// and dispatches of three items, in shuffled order with repeated texels: the same
// numbers as one dispatch per kind.
TEST(GlGradientBackend, SplitsBatchesAndPagesWithoutChangingResults) {
  const ParameterLayout L{5, 3};
  const Btf btf = randomBtf(7, randomSampling(11, 9, 80.0, 71), 72);
  GlGradientLimits small;
  small.pageBytes = 2 * std::size_t(btf.pairCount()) * 3 * sizeof(float);
  small.itemsPerDispatch = 3;
  GlGradientBackend split(context(), small), whole(context());
  split.bind(btf);
  whole.bind(btf);
  EXPECT_EQ(split.pageCount(), 4);
  EXPECT_EQ(whole.pageCount(), 1);

  std::vector<int> texels = {6, 0, 3, 3, 1, 5, 2, 4, 0, 6, 2, 5, 1};
  std::vector<std::vector<double>> xs;
  for (std::size_t i = 0; i < texels.size(); ++i)
    xs.push_back(randomParameters(L, 700 + i, -4, 24));
  auto evaluate = [&](GlGradientBackend& backend, std::vector<double>& f, std::vector<double>& g) {
    f.assign(texels.size(), 0.0);
    g.assign(texels.size() * L.size(), -1.0);
    std::vector<EvalItem> items;
    for (std::size_t i = 0; i < texels.size(); ++i)
      items.push_back(
          {texels[i], xs[i].data(), &f[i], i % 4 == 1 ? nullptr : g.data() + i * L.size()});
    backend.evaluate(L, items, BlockMask::all());
  };
  std::vector<double> fSplit, gSplit, fWhole, gWhole;
  evaluate(split, fSplit, gSplit);
  evaluate(whole, fWhole, gWhole);
  EXPECT_EQ(fSplit, fWhole);
  EXPECT_EQ(gSplit, gWhole);
  for (std::size_t i = 0; i < texels.size(); ++i) {
    const Reference ref = reference(L, xs[i], btf, texels[i]);
    expectNear(L, ref, fSplit[i], i % 4 == 1 ? nullptr : gSplit.data() + i * L.size(),
               BlockMask::all(), floatTolerance(L, xs[i]), "item " + std::to_string(i));
  }
  // Programs are cached per (J, Np, kind): value only and all blocks.
  EXPECT_EQ(whole.programCount(), 2);
  evaluate(whole, fWhole, gWhole);
  EXPECT_EQ(whole.programCount(), 2);

  // The mu systems over the same pages.
  std::vector<double> aSplit(texels.size() * L.J * L.J), bSplit(texels.size() * L.J * 3);
  std::vector<double> aWhole(aSplit.size()), bWhole(bSplit.size());
  std::vector<MuSystemItem> sSplit, sWhole;
  for (std::size_t i = 0; i < texels.size(); ++i) {
    sSplit.push_back(
        {texels[i], xs[i].data(), aSplit.data() + i * L.J * L.J, bSplit.data() + i * L.J * 3});
    sWhole.push_back(
        {texels[i], xs[i].data(), aWhole.data() + i * L.J * L.J, bWhole.data() + i * L.J * 3});
  }
  split.muSystems(L, sSplit);
  whole.muSystems(L, sWhole);
  EXPECT_EQ(aSplit, aWhole);
  EXPECT_EQ(bSplit, bWhole);
}

// The lobe values G_j of Eq. (4) at one pair, in double: the reference with unit mu_j.
std::vector<double> lobeValues(const ParameterLayout& L, std::vector<double> x,
                               const Eigen::Vector3d& l, const Eigen::Vector3d& v) {
  std::vector<double> G(std::size_t(L.J));
  for (int j = 0; j < L.J; ++j) {
    for (int jj = 0; jj < L.J; ++jj)
      for (int c = 0; c < 3; ++c) x[L.mu(jj, c)] = jj == j && c == 0 ? 1.0 : 0.0;
    G[std::size_t(j)] = model::evaluate(L, x.data(), l, v)[0];
  }
  return G;
}

// A = G^T W G and B = G^T W rho against double sums in the test and the float CPU
// backend, relative to the magnitudes sum w G_j G_jj and sum w G_j |rho_c| of
// reference(); A's terms have two G factors, hence twice floatTolerance.
TEST(GlGradientBackend, MuSystemsMatchDoubleSumsAndCpu) {
  CpuGradientBackend cpu;
  for (const GlGradientLimits& limits : threadVariants())
    for (const Case& c : cases()) {
      if (!runsWith(limits, c.L)) continue;
      GlGradientBackend gl(context(), limits);
      SCOPED_TRACE(c.name + ", " + describe(gl));
      const ParameterLayout& L = c.L;
      const int J = L.J, T = c.btf.texelCount();
      gl.bind(c.btf);
      cpu.bind(c.btf);
      std::vector<double> A(std::size_t(T) * J * J), B(std::size_t(T) * J * 3);
      std::vector<double> Ac(A.size()), Bc(B.size());
      std::vector<MuSystemItem> items, itemsCpu;
      for (int t = 0; t < T; ++t) {
        items.push_back(
            {t, c.x[std::size_t(t)].data(), A.data() + t * J * J, B.data() + t * J * 3});
        itemsCpu.push_back(
            {t, c.x[std::size_t(t)].data(), Ac.data() + t * J * J, Bc.data() + t * J * 3});
      }
      gl.muSystems(L, items);
      cpu.muSystems(L, itemsCpu);
      const Sampling& S = c.btf.sampling();
      for (int t = 0; t < T; ++t) {
        std::vector<double> Aref(std::size_t(J) * J, 0.0), Bref(std::size_t(J) * 3, 0.0);
        for (int k = 0; k < S.pairCount(); ++k) {
          const auto G = lobeValues(L, c.x[std::size_t(t)], S.light(k).w, S.view(k).w);
          const double w = S.weight(k);
          for (int j = 0; j < J; ++j) {
            for (int jj = 0; jj < J; ++jj) Aref[j * J + jj] += w * G[j] * G[jj];
            for (int ch = 0; ch < 3; ++ch) Bref[j * 3 + ch] += w * G[j] * c.btf.at(t, k, ch);
          }
        }
        const Reference ref = reference(L, c.x[std::size_t(t)], c.btf, t);
        const double tol = 2.0 * floatTolerance(L, c.x[std::size_t(t)]);
        for (int i = 0; i < J * J; ++i) {
          const double a = A[std::size_t(t) * J * J + i];
          EXPECT_LE(std::abs(a - Aref[i]), tol * ref.AMagnitude[i]) << "texel " << t << " A " << i;
          EXPECT_LE(std::abs(a - Ac[std::size_t(t) * J * J + i]), 2.0 * tol * ref.AMagnitude[i])
              << "texel " << t << " A " << i << " (cpu)";
        }
        for (int i = 0; i < J * 3; ++i) {
          const double b = B[std::size_t(t) * J * 3 + i];
          EXPECT_LE(std::abs(b - Bref[i]), tol * ref.BMagnitude[i]) << "texel " << t << " B " << i;
          EXPECT_LE(std::abs(b - Bc[std::size_t(t) * J * 3 + i]), 2.0 * tol * ref.BMagnitude[i])
              << "texel " << t << " B " << i << " (cpu)";
        }
      }
    }
}

// The whole batched fit (initial guess, block alternation with the exact mu solve,
// joint L-BFGS-B, LM polish) on 16 texels of the default material: the GL backend
// reaches the CPU backend's error within 5 % relative. The two differ only in float
// rounding, which the nonconvex fit amplifies into other stopping points: CPU fits
// of the same data changed at the rounding level (each sample times 1 + u * 1.2e-7,
// 6 draws) ended at SE 7.89-8.24 % against 7.95 % unchanged, a 3.6 % spread, and the
// sanitizer build's rounding moved the CPU fit 2.4 % from GL's. 5 % allows that; a
// wrong gradient does not (the solver would stop early, or the mu solve would be off).
TEST(GlGradientBackend, BatchedFitReachesTheCpuError) {
  synth::MaterialSpec spec;
  spec.width = spec.height = 4;
  const Btf btf = synth::generate(spec);
  FitSettings settings;
  settings.lobes = 4;
  settings.jointIterations = 60;
  settings.lmIterations = 5;
  std::vector<int> texels(std::size_t(btf.texelCount()));
  std::iota(texels.begin(), texels.end(), 0);

  auto fit = [&](GradientBackend& backend) {
    TexelFitter fitter(backend, btf, settings);
    std::vector<double> params(std::size_t(btf.texelCount()) * fitter.layout().size());
    fitter.fit(texels, params);
    const std::vector<double> e = fitter.errors(texels, params);
    double err = 0.0, ref = 0.0;
    for (int t : texels) {
      err += e[std::size_t(t)];
      ref += fitter.norm2()[std::size_t(t)];
    }
    return 100.0 * err / ref;
  };
  CpuGradientBackend cpu;
  GlGradientBackend gl(context());
  const double seCpu = fit(cpu), seGl = fit(gl);
  RecordProperty("se_ratio_cpu", std::to_string(seCpu));
  RecordProperty("se_ratio_gl", std::to_string(seGl));
  EXPECT_GT(seCpu, 0.0);
  EXPECT_LE(std::abs(seGl - seCpu), 0.05 * seCpu)
      << "SE ratio gl " << seGl << " % vs cpu " << seCpu << " %";
}

}  // namespace
}  // namespace lobe::gpu
