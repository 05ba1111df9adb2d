// The real-time renderer of section 6.3 against the CPU: texture-space slices from
// the fragment shaders equal model::evaluate on the same half-quantised parameters
// (filter-then-reconstruct with the trilinear blend spelled out on the CPU,
// reconstruct-then-filter as the CPU average of evaluations), raw-data rendering
// returns measured pairs and blends between them convexly, scenes are finite, lit
// and black below the horizon, and `lobe render` keeps its CLI contract. These
// tests never skip: no GL 4.3 context is a failure.

#include <Imath/half.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "CliRun.h"
#include "GlMesh.h"
#include "OffscreenTarget.h"
#include "ParameterTextures.h"
#include "RawBtfTextures.h"
#include "Renderer.h"
#include "lobe/btf/Btf.h"
#include "lobe/gpu/Camera.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/Mesh.h"
#include "lobe/gpu/NearestDirections.h"
#include "lobe/gpu/ParameterMips.h"
#include "lobe/gpu/SliceReference.h"
#include "lobe/io/BtfSource.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/project/Project.h"
#include "lobe/synth/CoordinateSynthesis.h"

namespace lobe::gpu {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;

GlContext& context() {
  static std::unique_ptr<GlContext> ctx = GlContext::createHeadless();
  ctx->makeCurrent();  // other test files in this binary own contexts too
  return *ctx;
}

// Parameters like a fit's: lobe j plays the same role in every texel (docs/MODEL.md:
// lobe order is kept across texels), so each lobe has a base centre, bandwidth and
// colour that texels vary around. Blends of neighbouring texels then stay well
// conditioned, as in a fitted project (a blend of two opposite centres would be
// near zero length, where any normalisation, in float or double, is ill posed).
std::vector<ParameterMip> plausiblePyramid(const ParameterLayout& L, int size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Vector3d> baseCentre(std::size_t(L.J * L.Np));
  std::vector<double> baseLambda(std::size_t(L.J * L.Np));
  std::vector<Vector3d> baseMu(std::size_t(L.J));
  for (int j = 0; j < L.J; ++j) {
    baseMu[std::size_t(j)] = Vector3d(0.4 + 0.3 * u(rng), 0.4 + 0.3 * u(rng), 0.4 + 0.3 * u(rng));
    for (int n = 0; n < L.Np; ++n) {
      baseCentre[std::size_t(j * L.Np + n)] =
          Vector3d(0.5 * u(rng), 0.5 * u(rng), 1.0).normalized();
      // Mostly sharp lobes, one broad negative bandwidth (section 7.2 allows [-32, 32]).
      baseLambda[std::size_t(j * L.Np + n)] = j == L.J - 1 && n == 0 ? -1.5 : 16.0 + 14.0 * u(rng);
    }
  }
  std::vector<ParameterMip> levels;
  for (int s = size; s >= 1; s /= 2) {
    ParameterMip m{s, s, std::vector<double>(std::size_t(s * s * L.size()))};
    for (int t = 0; t < s * s; ++t) {
      double* x = m.params.data() + std::size_t(t) * std::size_t(L.size());
      for (int j = 0; j < L.J; ++j) {
        const double tint = 1.0 + 0.5 * u(rng);
        for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = baseMu[std::size_t(j)][c] * tint;
        for (int n = 0; n < L.Np; ++n) {
          const Vector3d xi =
              baseCentre[std::size_t(j * L.Np + n)] + 0.25 * Vector3d(u(rng), u(rng), u(rng));
          for (int a = 0; a < 3; ++a) x[L.xi(j, n) + a] = xi[a] * (1.0 + 0.3 * u(rng));
          x[L.lambda(j, n)] = baseLambda[std::size_t(j * L.Np + n)] * (1.0 + 0.2 * u(rng));
        }
      }
      // Halfway, light and view parameterisations (section 6.1), moved a little.
      const double alpha0[3][2] = {{1, 1}, {1, 0}, {0, 1}};
      for (int n = 0; n < L.Np; ++n)
        for (int i = 0; i < 2; ++i)
          x[L.alpha(n, i)] = std::clamp(alpha0[n % 3][i] + 0.15 * u(rng), -1.0, 1.0);
    }
    levels.push_back(std::move(m));
  }
  return levels;
}

// Section 6.3's fixture: J = 8, Np = 3 over a 32 x 32 pyramid (6 mips).
struct ParameterFixture {
  ParameterLayout L{8, 3};
  ParameterMips mips{L, plausiblePyramid(L, 32, 11)};
};

const ParameterFixture& fixture() {
  static const ParameterFixture f;
  return f;
}

Vector3d fromDegrees(double thetaDeg, double phiDeg) {
  return Direction::fromDegrees(thetaDeg, phiDeg).w;
}

// The float evaluation's error scale at parameters x: sum_j |mu_j| G_j (1 + sum_n
// |lambda_jn|). GPU and CPU start from the same numbers; the float path rounds the
// filter's blend and the centres' normalisation (a few ulps, 2^-24 each), then the
// exponent sum_n lambda_n (psi . xi - 1) carries |lambda_n| times the dot products'
// few ulps, and exp() turns that absolute exponent error into a relative one on
// G_j. Each lobe's error is thus ~ |mu_j| G_j (1 + sum |lambda|) ulps; the tests
// allow 16 ulps (2^-20) of that scale, ample for the ~6 roundings on the way and
// still 1000 times below what a wrong tap, level or weight gives.
double errorScale(const ParameterLayout& L, const double* x, const Vector3d& l, const Vector3d& v) {
  std::vector<double> one(x, x + L.size());
  double scale = 0.0;
  for (int j = 0; j < L.J; ++j) {
    for (int k = 0; k < L.J; ++k)
      for (int c = 0; c < 3; ++c) one[std::size_t(L.mu(k, c))] = k == j && c == 0 ? 1.0 : 0.0;
    const double G = model::evaluate(L, one.data(), l, v)[0];
    double lambdas = 1.0, mu = 0.0;
    for (int n = 0; n < L.Np; ++n) lambdas += std::abs(x[L.lambda(j, n)]);
    for (int c = 0; c < 3; ++c) mu = std::max(mu, std::abs(x[L.mu(j, c)]));
    scale += mu * G * lambdas;
  }
  return scale;
}
constexpr double kUlps = 1.0 / (1 << 20);

// The error scale of one pixel, over the parameters its filter blends.
double pixelScale(const SliceReference& ref, const ParameterMips& mips, double u, double v,
                  double lod, const RenderOptions& options, const Vector3d& l, const Vector3d& w) {
  const ParameterLayout& L = mips.layout();
  double scale = 0.0;
  std::vector<double> blend(std::size_t(L.size()), 0.0);
  for (const SliceReference::Tap& t : ref.taps(u, v, lod, options.filter)) {
    if (options.mode == RenderMode::ReconstructThenFilter)
      scale += t.weight * errorScale(L, mips.texel(t.mip, t.x, t.y), l, w);
    for (int i = 0; i < L.size(); ++i)
      blend[std::size_t(i)] += t.weight * mips.texel(t.mip, t.x, t.y)[i];
  }
  if (options.mode == RenderMode::FilterThenReconstruct) scale = errorScale(L, blend.data(), l, w);
  return scale;
}

struct Comparison {
  double worstRatio = 0.0;  // max |gpu - cpu| / tolerance
  double maxAbs = 0.0, maxValue = 0.0;
  double lod = 0.0;  // the level of detail the CPU blend used
};

// Every pixel of a GPU slice against the CPU's at level of detail lod.
Comparison compareAt(const std::vector<float>& gpu, int width, int height, double lod,
                     const Vector3d& l, const Vector3d& v, const RenderOptions& options) {
  const ParameterFixture& f = fixture();
  const SliceReference ref(f.mips);
  RenderOptions fixed = options;
  fixed.lod = float(lod);
  const std::vector<float> cpu = ref.render(width, height, l, v, fixed);
  Comparison c;
  c.lod = lod;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double u = (x + 0.5) / width, t = (y + 0.5) / height;
      const double tol = kUlps * pixelScale(ref, f.mips, u, t, lod, options, l, v) + 1e-7;
      for (int ch = 0; ch < 3; ++ch) {
        const std::size_t i = (std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3 + ch;
        const double d = std::abs(double(gpu[i]) - double(cpu[i]));
        EXPECT_TRUE(std::isfinite(gpu[i]));
        c.worstRatio = std::max(c.worstRatio, d / tol);
        c.maxAbs = std::max(c.maxAbs, d);
        c.maxValue = std::max(c.maxValue, std::abs(double(cpu[i])));
      }
    }
  return c;
}

std::vector<float> renderGpuSlice(int width, int height, const Vector3d& l, const Vector3d& v,
                                  const RenderOptions& options) {
  GlContext& ctx = context();
  static ParameterTextures textures(ctx, fixture().mips);
  Renderer renderer(ctx, &textures, nullptr);
  OffscreenTarget target(ctx, width, height);
  renderer.renderSlice(target, l.cast<float>(), v.cast<float>(), options);
  return target.readRgb();
}

// A slice with a fixed level of detail: the CPU blend at exactly that level.
Comparison compareSlice(int width, int height, const Vector3d& l, const Vector3d& v,
                        const RenderOptions& options) {
  const SliceReference ref(fixture().mips);
  const double lod = options.lod ? double(*options.lod) : ref.levelOfDetail(width, height);
  return compareAt(renderGpuSlice(width, height, l, v, options), width, height, lod, l, v, options);
}

// A slice at the hardware's own level of detail. GL lets a driver approximate the
// scale factor rho and its log2 (GL 4.6, 8.14.1); llvmpipe takes 0.5 fastlog2(rho^2)
// with a piecewise linear log2 (0.389 for log2(4/3) = 0.415), NVIDIA keeps 8 bits
// of fraction. A slice has one level of detail for every pixel, so it is found as
// the lambda at which the CPU blend fits the GPU image best (a grid, then golden
// section search on the largest difference); the comparison then holds every
// pixel to the same tolerance as at a fixed level, and lambda must lie within
// 0.05 of log2(rho) (fastlog2's error is at most 0.086, halved). A wrong tap,
// weight or level fits no lambda; weights of the wrong level (1 - f for f) would
// need lambda off by |1 - 2f|, which the cases below keep above 0.17.
Comparison compareSliceAtHardwareLod(int width, int height, const Vector3d& l, const Vector3d& v,
                                     RenderOptions options) {
  const ParameterFixture& f = fixture();
  const SliceReference ref(f.mips);
  options.lod.reset();
  const std::vector<float> gpu = renderGpuSlice(width, height, l, v, options);
  auto error = [&](double lod) {
    RenderOptions fixed = options;
    fixed.lod = float(lod);
    const std::vector<float> cpu = ref.render(width, height, l, v, fixed);
    double e = 0.0;
    for (std::size_t i = 0; i < cpu.size(); ++i)
      e = std::max(e, std::abs(double(gpu[i]) - double(cpu[i])));
    return e;
  };
  const double exact = ref.levelOfDetail(width, height);
  double best = exact, bestError = error(exact);
  for (double lod = std::max(0.0, exact - 0.1); lod <= exact + 0.1; lod += 0.002)
    if (const double e = error(lod); e < bestError) std::tie(best, bestError) = std::pair(lod, e);
  double a = std::max(0.0, best - 0.002), b = best + 0.002;
  const double g = (std::sqrt(5.0) - 1.0) / 2.0;
  while (b - a > 1e-9) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (error(c) < error(d))
      b = d;
    else
      a = c;
  }
  const double lod = error(0.5 * (a + b)) < bestError ? 0.5 * (a + b) : best;
  EXPECT_NEAR(lod, exact, 0.05) << width << "x" << height;
  return compareAt(gpu, width, height, lod, l, v, options);
}

// ---- CPU pieces -------------------------------------------------------------

TEST(ParameterMips, KeepsTheLevelsOfGlsMipChain) {
  const ParameterLayout L{2, 1};
  auto level = [&](int w, int h) {
    return ParameterMip{w, h, std::vector<double>(std::size_t(w * h * L.size()), 0.5)};
  };
  const ParameterMips square(
      L, {level(32, 32), level(16, 16), level(8, 8), level(4, 4), level(2, 2), level(1, 1)});
  EXPECT_EQ(square.count(), 6);
  EXPECT_EQ(square.mipOfLevel(0), 5);  // the coarsest pyramid level is the last mip
  EXPECT_EQ(square.mipOfLevel(5), 0);
  // The pyramid rounds 5 up to 3; GL's chain goes 5 -> 2: only mip 0 fits.
  const ParameterMips odd(L, {level(5, 3), level(3, 2), level(2, 1), level(1, 1)});
  EXPECT_EQ(odd.count(), 1);
  EXPECT_EQ(odd.pyramidLevels(), 4);
  EXPECT_EQ(odd.mipOfLevel(3), 0);
  EXPECT_EQ(odd.mipOfLevel(2), -1);
  // 6 -> 3 -> 1 (GL) against 6 -> 3 -> 2 -> 1 (pyramid): the first two fit.
  const ParameterMips six(L, {level(6, 6), level(3, 3), level(2, 2), level(1, 1)});
  EXPECT_EQ(six.count(), 2);
  // Stored like the project: centres normalised, numbers in half precision.
  EXPECT_EQ(square.texel(0, 0, 0)[L.xi(0, 0)], double(float(Imath::half(0.5f / std::sqrt(0.75f)))));
}

TEST(SliceReference, IsTheModelAtOnePixelPerTexelAndBlendsLikeGl) {
  const ParameterFixture& f = fixture();
  const SliceReference ref(f.mips);
  const Vector3d l = fromDegrees(30, 40), v = fromDegrees(15, 200);
  const std::vector<float> img = ref.render(32, 32, l, v);
  for (int t = 0; t < 32 * 32; ++t) {
    const Vector3d rho = model::evaluate(f.L, f.mips.texel(0, t % 32, t / 32), l, v);
    for (int c = 0; c < 3; ++c) ASSERT_FLOAT_EQ(img[std::size_t(3 * t + c)], float(rho[c]));
  }
  EXPECT_DOUBLE_EQ(ref.levelOfDetail(32, 32), 0.0);
  EXPECT_DOUBLE_EQ(ref.levelOfDetail(16, 16), 1.0);
  EXPECT_DOUBLE_EQ(ref.levelOfDetail(32, 8), 2.0);  // the larger axis decides
  EXPECT_DOUBLE_EQ(ref.levelOfDetail(100, 100), 0.0);
  // Between the centres of texels (3, 5) and (4, 5) of mip 0, a quarter of the way to
  // mip 1: weights 3/8, 3/8 and 1/4 over mip 1's 4 taps.
  const auto taps = ref.taps(4.0 / 32, 5.5 / 32, 0.25, TextureFilter::Trilinear);
  double sum = 0.0, mip0 = 0.0;
  for (const auto& t : taps) {
    sum += t.weight;
    if (t.mip == 0 && t.weight > 0.0) {
      mip0 += t.weight;
      EXPECT_EQ(t.y, 5);
      EXPECT_TRUE(t.x == 3 || t.x == 4);
      EXPECT_DOUBLE_EQ(t.weight, 0.375);
    }
  }
  EXPECT_DOUBLE_EQ(sum, 1.0);
  EXPECT_DOUBLE_EQ(mip0, 0.75);
}

TEST(NearestDirections, CandidateCellsHoldTheFourNearestAndBlendsAreConvex) {
  std::vector<Vector3f> dirs;
  for (const Direction& d : Sampling::ubo2003Directions()) dirs.push_back(d.w.cast<float>());
  const NearestDirections nd(dirs);
  EXPECT_LE(nd.candidateCount(), 16);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int trial = 0; trial < 20000; ++trial) {
    const float theta = std::acos(u(rng)), phi = 2.0f * std::numbers::pi_v<float> * u(rng);
    const Vector3f w(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                     std::cos(theta));
    std::vector<std::pair<float, int>> all;
    for (int i = 0; i < nd.size(); ++i) all.push_back({(dirs[std::size_t(i)] - w).norm(), i});
    std::sort(all.begin(), all.end());
    const auto cell = nd.cellOf(w);
    const auto* list = nd.candidates().data() +
                       (std::size_t(cell[1]) * std::size_t(nd.gridSize()) + std::size_t(cell[0])) *
                           std::size_t(nd.candidateCount());
    for (int k = 0; k < 4; ++k)
      ASSERT_NE(
          std::find(list, list + nd.candidateCount(), std::uint16_t(all[std::size_t(k)].second)),
          list + nd.candidateCount())
          << "cell (" << cell[0] << ", " << cell[1] << ") misses neighbour " << k;
    const NearestDirections::Blend b = nd.blend(w);
    float sum = 0.0f;
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(b.weight[std::size_t(k)], 0.0f);
      EXPECT_EQ(b.index[std::size_t(k)], all[std::size_t(k)].second);
      sum += b.weight[std::size_t(k)];
    }
    EXPECT_NEAR(sum, 1.0f, 1e-6f);
  }
  // A measured direction is returned alone (to half precision, the data's).
  const NearestDirections::Blend at = nd.blend(dirs[17]);
  EXPECT_EQ(at.index[0], 17);
  EXPECT_GT(at.weight[0], 1.0f - 1e-4f);
  // Continuity: across the point where the 3rd and 4th nearest swap, the blend
  // (as weights per direction) moves by little for a small step.
  const Vector3f a = (dirs[1] + dirs[2] + dirs[7]).normalized();
  auto perDirection = [&](const Vector3f& w) {
    std::vector<float> out(dirs.size(), 0.0f);
    const auto b = nd.blend(w.normalized());
    for (int k = 0; k < 3; ++k)
      out[std::size_t(b.index[std::size_t(k)])] += b.weight[std::size_t(k)];
    return out;
  };
  for (int step = 0; step < 200; ++step) {
    const Vector3f w0 = a + Vector3f(0.002f * step, 0.0f, 0.0f);
    const Vector3f w1 = a + Vector3f(0.002f * (step + 1), 0.0f, 0.0f);
    const auto b0 = perDirection(w0), b1 = perDirection(w1);
    float change = 0.0f;
    for (std::size_t i = 0; i < b0.size(); ++i) change += std::abs(b1[i] - b0[i]);
    EXPECT_LT(change, 0.05f) << "step " << step;
  }
}

// ---- (a), (b): parameter slices ---------------------------------------------------

TEST(RendererSlice, FilterThenReconstructIsTheModelPerTexelWithoutMips) {
  // Level 0, nearest, one pixel per texel: every pixel is one stored texel.
  RenderOptions o;
  o.filter = TextureFilter::Nearest;
  const Comparison c = compareSlice(32, 32, fromDegrees(45, 60), fromDegrees(30, 250), o);
  EXPECT_LT(c.worstRatio, 1.0) << "max |gpu - cpu| = " << c.maxAbs << " of " << c.maxValue;
  std::printf("[ info ] nearest 32x32: worst error / tolerance %.3g, max abs %.3g of %.3g\n",
              c.worstRatio, c.maxAbs, c.maxValue);
  // The same with the trilinear filter: at texel centres and lod 0 it reads one texel.
  const Comparison t = compareSlice(32, 32, fromDegrees(45, 60), fromDegrees(30, 250), {});
  EXPECT_LT(t.worstRatio, 1.0);
}

struct SliceCase {
  int w, h;
  std::optional<float> lod;  // none: the hardware's
};

void expectSlicesMatch(RenderMode mode, const std::vector<SliceCase>& cases, const Vector3d& l,
                       const Vector3d& v) {
  for (const SliceCase& k : cases) {
    RenderOptions o;
    o.mode = mode;
    o.lod = k.lod;
    // Whole levels (size a power of two below 32) need no fitted lambda.
    const bool wholeLevel = k.lod || (k.w == k.h && (32 % k.w) == 0);
    const Comparison c =
        wholeLevel ? compareSlice(k.w, k.h, l, v, o) : compareSliceAtHardwareLod(k.w, k.h, l, v, o);
    EXPECT_LT(c.worstRatio, 1.0) << toString(mode) << " " << k.w << "x" << k.h
                                 << ": max |gpu - cpu| = " << c.maxAbs << " of " << c.maxValue;
    std::printf(
        "[ info ] %s %dx%d at lod %.4f: worst error / tolerance %.3g, max abs %.3g of %.3g\n",
        toString(mode), k.w, k.h, c.lod, c.worstRatio, c.maxAbs, c.maxValue);
  }
}

TEST(RendererSlice, FilterThenReconstructMatchesTheCpuTrilinearBlend) {
  // Smaller slices read coarser mips: 16 and 8 are whole levels (1 and 2), 24, 28
  // and 20 x 12 fractional ones (log2 rho = 0.415, 0.193, 1.415), and fixed levels
  // of detail 1.5 and 0.75 test the blend at a known fraction.
  expectSlicesMatch(RenderMode::FilterThenReconstruct,
                    {{16, 16, {}},
                     {8, 8, {}},
                     {24, 24, {}},
                     {28, 28, {}},
                     {20, 12, {}},
                     {32, 32, 1.5f},
                     {13, 29, 0.75f}},
                    fromDegrees(60, 10), fromDegrees(20, 130));
}

TEST(RendererSlice, ReconstructThenFilterMatchesTheCpuAverageOfEvaluations) {
  expectSlicesMatch(
      RenderMode::ReconstructThenFilter,
      {{32, 32, {}}, {16, 16, {}}, {24, 24, {}}, {20, 12, {}}, {32, 32, 2.25f}, {13, 29, 0.75f}},
      fromDegrees(30, 300), fromDegrees(45, 90));
}

TEST(RendererSlice, TheTwoOrdersAgreeOnTexelsAndDifferWhenMinifying) {
  GlContext& ctx = context();
  const ParameterFixture& f = fixture();
  ParameterTextures textures(ctx, f.mips);
  Renderer renderer(ctx, &textures, nullptr);
  auto render = [&](int size, RenderMode mode) {
    OffscreenTarget target(ctx, size, size);
    RenderOptions o;
    o.mode = mode;
    renderer.renderSlice(target, fromDegrees(50, 0).cast<float>(), fromDegrees(10, 0).cast<float>(),
                         o);
    return target.readRgb();
  };
  auto maxDifference = [](const std::vector<float>& a, const std::vector<float>& b) {
    double d = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, double(std::abs(a[i] - b[i])));
    return d;
  };
  // One pixel per texel: both read a single texel.
  EXPECT_LT(maxDifference(render(32, RenderMode::FilterThenReconstruct),
                          render(32, RenderMode::ReconstructThenFilter)),
            1e-5);
  // Minified: rho^ is not linear in its parameters, so the orders differ.
  EXPECT_GT(maxDifference(render(24, RenderMode::FilterThenReconstruct),
                          render(24, RenderMode::ReconstructThenFilter)),
            1e-3);
}

// ---- (c): raw data ------------------------------------------------------------

// An 8 x 8 BTF over UBO2003's 81 x 81 pairs (6561: several pages of layers) with
// values that differ for every texel and pair.
const Btf& rawFixture() {
  static const Btf btf = [] {
    Btf b(8, 8, Sampling::ubo2003());
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.05f, 1.0f);
    for (float& x : b.data()) x = u(rng);
    return b;
  }();
  return btf;
}

float asHalf(float x) {
  return float(Imath::half(x));
}

TEST(RendererRaw, MeasuredPairsComeBackExactly) {
  GlContext& ctx = context();
  const Btf& btf = rawFixture();
  const auto source = io::memorySource(btf, "memory", 1);
  for (int pageLayers : {0, 1000}) {  // the driver's pages (2048 layers), and 7 pages
    RawBtfTextures raw(ctx, *source, pageLayers);
    EXPECT_EQ(raw.pages(), (6561 + raw.pageLayers() - 1) / raw.pageLayers());
    Renderer renderer(ctx, nullptr, &raw);
    OffscreenTarget target(ctx, 8, 8);
    const Sampling& S = btf.sampling();
    for (int k : {0, 1, 80, 2047, 2048, 3000, 4100, 6560}) {
      RenderOptions o;
      o.mode = RenderMode::RawData;
      renderer.renderSlice(target, S.light(k).w.cast<float>(), S.view(k).w.cast<float>(), o);
      const std::vector<float> img = target.readRgb();
      for (int t = 0; t < btf.texelCount(); ++t)
        for (int c = 0; c < 3; ++c) {
          // Stored as half; the blend's other weights are below 1e-5 (NearestDirections.h).
          const float want = btf.at(t, k, c);
          ASSERT_NEAR(img[std::size_t(3 * t + c)], want, std::abs(want) * (1.0f / 2048) + 1e-6f)
              << "pair " << k << " texel " << t << " pages " << raw.pages();
        }
    }
  }
}

TEST(RendererRaw, BetweenPairsIsTheConvexBlendOfTheNearestNeighbours) {
  GlContext& ctx = context();
  const Btf& btf = rawFixture();
  const auto source = io::memorySource(btf, "memory", 1);
  RawBtfTextures raw(ctx, *source);
  Renderer renderer(ctx, nullptr, &raw);
  OffscreenTarget target(ctx, 8, 8);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> theta(0.0, 80.0), phi(0.0, 360.0);
  for (int trial = 0; trial < 12; ++trial) {
    const Vector3f l = fromDegrees(theta(rng), phi(rng)).cast<float>();
    const Vector3f v = fromDegrees(theta(rng), phi(rng)).cast<float>();
    RenderOptions o;
    o.mode = RenderMode::RawData;
    renderer.renderSlice(target, l, v, o);
    const std::vector<float> img = target.readRgb();
    const auto bl = raw.lights().blend(l), bv = raw.views().blend(v);
    for (int t = 0; t < btf.texelCount(); ++t)
      for (int c = 0; c < 3; ++c) {
        float lo = 1e30f, hi = -1e30f;
        double want = 0.0;
        for (int b = 0; b < 3; ++b)
          for (int a = 0; a < 3; ++a) {
            const int k =
                btf.sampling().pairIndex(bl.index[std::size_t(a)], bv.index[std::size_t(b)]);
            const float x = asHalf(btf.at(t, k, c));
            lo = std::min(lo, x);
            hi = std::max(hi, x);
            want += double(bl.weight[std::size_t(a)]) * bv.weight[std::size_t(b)] * x;
          }
        const float got = img[std::size_t(3 * t + c)];
        // Convex: within the neighbours' range (float rounding of 9 terms aside).
        EXPECT_GE(got, lo - 1e-6f);
        EXPECT_LE(got, hi + 1e-6f);
        // The same weights as the CPU twin: float weights of distances computed in
        // another order differ by a few ulps of r_4 / r_i (<= 1e-5 away from ties).
        EXPECT_NEAR(got, want, 2e-5) << "trial " << trial << " texel " << t;
      }
  }
}

// ---- (d): scenes -----------------------------------------------------------------

TEST(RendererScene, SphereAndPlaneAreFiniteLitAndBlackBelowTheHorizon) {
  GlContext& ctx = context();
  const ParameterFixture& f = fixture();
  ParameterTextures textures(ctx, f.mips);
  const auto source = io::memorySource(rawFixture(), "memory", 1);
  RawBtfTextures raw(ctx, *source);
  Renderer renderer(ctx, &textures, &raw);
  const GlMesh sphere(ctx, Mesh::sphere());
  const GlMesh plane(ctx, Mesh::plane());
  OffscreenTarget target(ctx, 64, 48);
  const Camera front = Camera::orbit({0, 0, 0}, 3.2f, 0.0f, 0.0f);
  auto pixel = [&](const std::vector<float>& img, int x, int y) {
    const float* p = img.data() + (std::size_t(y) * 64 + std::size_t(x)) * 3;
    return Vector3f(p[0], p[1], p[2]);
  };
  for (RenderMode mode : {RenderMode::FilterThenReconstruct, RenderMode::ReconstructThenFilter,
                          RenderMode::RawData}) {
    RenderOptions o;
    o.mode = mode;
    // Sphere lit from +x (right on screen) and from the camera: all lit where it is.
    const DirectionalLight two[] = {{{1, 0, 0}, {1, 1, 1}}, {{0, 0.3f, 1}, {0.5f, 0.5f, 0.5f}}};
    renderer.renderScene(target, sphere, front, two, o, {4, 2});
    std::vector<float> img = target.readRgb();
    for (float x : img) ASSERT_TRUE(std::isfinite(x)) << toString(mode);
    EXPECT_GT(pixel(img, 32, 24).sum(), 0.0f) << toString(mode);  // the sphere's centre
    EXPECT_EQ(pixel(img, 1, 1).sum(), 0.0f) << toString(mode);    // background
    // Only the +x light: the left half of the sphere faces away from it, black; the right is lit.
    renderer.renderScene(target, sphere, front, std::span(two, 1), o, {4, 2});
    img = target.readRgb();
    EXPECT_EQ(pixel(img, 22, 24).sum(), 0.0f) << toString(mode);
    EXPECT_GT(pixel(img, 40, 24).sum(), 0.0f) << toString(mode);
    // A plane seen from above, lit from below its horizon: black everywhere.
    const Camera above = Camera::orbit({0, 0, 0}, 3.0f, 0.0f, 60.0f);
    const DirectionalLight below[] = {{{0.3f, -1, 0.2f}, {1, 1, 1}}, {{0, -0.1f, 1}, {1, 1, 1}}};
    renderer.renderScene(target, plane, above, below, o, {3, 3});
    img = target.readRgb();
    for (float x : img) ASSERT_EQ(x, 0.0f) << toString(mode);
    // ... and lit from above: non-black where the plane is (the image centre).
    const DirectionalLight overhead[] = {{{0.2f, 1, 0.1f}, {1, 1, 1}}};
    renderer.renderScene(target, plane, above, overhead, o, {3, 3});
    img = target.readRgb();
    EXPECT_GT(pixel(img, 32, 24).sum(), 0.0f) << toString(mode);
    for (float x : img) ASSERT_TRUE(std::isfinite(x));
  }
}

TEST(Mesh, TangentFramesAreOrthonormalAndPointUpTheImage) {
  for (const Mesh& m : {Mesh::plane(2.0f, 4), Mesh::sphere(1.0f, 16, 32), Mesh::cloth(2.0f, 24)}) {
    ASSERT_FALSE(m.indices().empty());
    for (std::size_t i = 0; i < m.vertices().size(); ++i) {
      const MeshVertex& v = m.vertices()[i];
      const Vector3f N(v.normal[0], v.normal[1], v.normal[2]);
      const Vector3f T(v.tangent[0], v.tangent[1], v.tangent[2]);
      EXPECT_NEAR(N.norm(), 1.0f, 1e-4f);
      EXPECT_NEAR(T.norm(), 1.0f, 1e-4f);
      EXPECT_NEAR(N.dot(T), 0.0f, 1e-4f);
      EXPECT_EQ(std::abs(v.tangent[3]), 1.0f);
    }
    // Triangles wind counter-clockwise seen from their normal's side.
    int agree = 0;
    for (std::size_t k = 0; k < m.indices().size(); k += 3) {
      const MeshVertex* p[3];
      for (int i = 0; i < 3; ++i) p[i] = &m.vertices()[m.indices()[k + std::size_t(i)]];
      auto pos = [](const MeshVertex* q) {
        return Vector3f(q->position[0], q->position[1], q->position[2]);
      };
      const Vector3f n = (pos(p[1]) - pos(p[0])).cross(pos(p[2]) - pos(p[0]));
      // The pole rows of the sphere are slivers of float-rounding size: no orientation.
      if (n.norm() < 1e-6f) {
        ++agree;
        continue;
      }
      agree += n.dot(Vector3f(p[0]->normal[0], p[0]->normal[1], p[0]->normal[2])) > 0.0f;
    }
    EXPECT_EQ(agree, int(m.indices().size() / 3)) << m.vertices().size();
  }
  // The plane's frame: T = +x, B = cross(N, T) * w = -z (the image's top row at -z, v = 0).
  const Mesh plane = Mesh::plane();
  const MeshVertex& p = plane.vertices()[0];
  EXPECT_EQ(p.uv[1], 0.0f);
  EXPECT_LT(p.position[2], 0.0f);
  EXPECT_EQ(p.tangent[3], 1.0f);
}

TEST(Camera, LooksAtItsTargetAndProjectsTheFrustum) {
  Camera c = Camera::orbit({1, 2, 3}, 4.0f, 30.0f, 20.0f, 60.0f);
  EXPECT_NEAR(c.distance(), 4.0f, 1e-5f);
  const Eigen::Matrix4f V = c.view(), P = c.projection(2.0f);
  const Eigen::Vector4f target = V * Eigen::Vector4f(1, 2, 3, 1);
  EXPECT_NEAR(target.x(), 0.0f, 1e-5f);
  EXPECT_NEAR(target.y(), 0.0f, 1e-5f);
  EXPECT_NEAR(target.z(), -4.0f, 1e-5f);  // straight ahead, down -z
  // The near plane maps to depth -1, the far plane to +1, the top edge of the
  // field of view to y = 1.
  auto ndc = [&](const Eigen::Vector4f& p) {
    const Eigen::Vector4f q = P * p;
    return Eigen::Vector3f(q.x() / q.w(), q.y() / q.w(), q.z() / q.w());
  };
  EXPECT_NEAR(ndc({0, 0, -c.nearPlane, 1}).z(), -1.0f, 1e-5f);
  EXPECT_NEAR(ndc({0, 0, -c.farPlane, 1}).z(), 1.0f, 1e-4f);
  EXPECT_NEAR(ndc({0, std::tan(30.0f * std::numbers::pi_v<float> / 180.0f), -1, 1}).y(), 1.0f,
              1e-5f);
  c.orbitBy(90.0f, 0.0f);
  EXPECT_NEAR(c.distance(), 4.0f, 1e-4f);
  c.dolly(0.5f);
  EXPECT_NEAR(c.distance(), 2.0f, 1e-4f);
}

// ---- (e): the CLI -------------------------------------------------------------------

namespace fs = std::filesystem;

using lobe::testing::CliResult;

class RenderCli : public lobe::testing::CliTest {
 protected:
  void SetUp() override {
    CliTest::SetUp();
    // A project over the default sample's 32 x 32 pyramid (made here, not fitted:
    // the CLI's contract does not depend on the fit).
    const ParameterFixture& f = fixture();
    Project p;
    p.input = "@default";
    p.settings.lobes = f.L.J;
    p.settings.variates = f.L.Np;
    std::vector<ParameterMip> levels = plausiblePyramid(f.L, 32, 11);
    p.width = p.height = 32;
    p.params = levels[0].params;
    for (std::size_t i = levels.size(); i-- > 1;)
      p.levels.push_back({levels[i].width, levels[i].height, levels[i].params});
    saveProject(path("p.lobe"), p);
  }
  void writeFile(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
  }
};

std::vector<float> readImage(const std::string& p, int& w, int& h) {
  auto in = OIIO::ImageInput::open(p);
  EXPECT_TRUE(in) << p;
  if (!in) return {};
  w = in->spec().width;
  h = in->spec().height;
  std::vector<float> px(std::size_t(w) * std::size_t(h) * 3);
  in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, px.data());
  return px;
}

TEST_F(RenderCli, GlAndCpuSlicesAgree) {
  const std::string common = path("p.lobe") + " --light 45,30 --view 15,200";
  for (const std::string& extra :
       {std::string(), std::string(" --size 24x24"), std::string(" --level 3"),
        std::string(" --mode reconstruct --size 20x12")}) {
    const CliResult gl = lobe("render " + common + extra + " -o " + path("gl.exr"));
    ASSERT_EQ(gl.code, 0) << extra << ": " << gl.err;
    const CliResult cpu = lobe("render " + common + extra + " --backend cpu -o " + path("cpu.exr"));
    ASSERT_EQ(cpu.code, 0) << extra << ": " << cpu.err;
    int w = 0, h = 0, w2 = 0, h2 = 0;
    const std::vector<float> a = readImage(path("gl.exr"), w, h);
    const std::vector<float> b = readImage(path("cpu.exr"), w2, h2);
    ASSERT_EQ(w, w2);
    ASSERT_EQ(h, h2);
    if (extra.empty()) {
      EXPECT_EQ(w, 32);
    }
    if (extra == " --level 3") {
      EXPECT_EQ(w, 8);  // level 3 of 0..5 is 8 x 8
    }
    double worst = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i)
      worst = std::max(worst, std::abs(double(a[i]) - b[i]) / (std::abs(double(b[i])) + 1e-3));
    // The .exr holds half floats: the two round to within 2 half ulps (2^-10) of each other.
    EXPECT_LT(worst, 1.0 / 1024) << extra;
  }
  const CliResult png = lobe("render " + common + " -o " + path("slice.png"));
  EXPECT_EQ(png.code, 0) << png.err;
  EXPECT_TRUE(fs::exists(path("slice.png")));
}

TEST_F(RenderCli, RawSliceAtAMeasuredPairIsTheMeasuredImage) {
  const std::string pair = " --light 30,60 --view 45,40 -o ";
  ASSERT_EQ(lobe("slice @default" + pair + path("measured.exr")).code, 0);
  const CliResult raw = lobe("render " + path("p.lobe") + " --mode raw" + pair + path("raw.exr"));
  ASSERT_EQ(raw.code, 0) << raw.err;
  int w = 0, h = 0;
  const std::vector<float> a = readImage(path("measured.exr"), w, h);
  const std::vector<float> b = readImage(path("raw.exr"), w, h);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(b[i], a[i], std::abs(a[i]) / 1024 + 1e-6);
}

TEST_F(RenderCli, ScenesRenderFromJson) {
  writeFile("scene.json", R"({
    "mesh": "sphere",
    "camera": {"eye": [0, 0.5, 3.2], "target": [0, 0, 0], "fov": 40},
    "lights": [{"direction": [1, 1, 1], "intensity": [1, 0.9, 0.8]},
               {"elevation": 20, "azimuth": 200, "intensity": 0.5}],
    "size": [80, 60],
    "tiling": [4, 2],
    "mode": "filter"
  })");
  for (const std::string mode : {"filter", "reconstruct", "raw"}) {
    const CliResult r = lobe("render " + path("p.lobe") + " --scene " + path("scene.json") +
                             " --mode " + mode + " -o " + path("scene.exr"));
    ASSERT_EQ(r.code, 0) << mode << ": " << r.err;
    int w = 0, h = 0;
    const std::vector<float> img = readImage(path("scene.exr"), w, h);
    EXPECT_EQ(w, 80);
    EXPECT_EQ(h, 60);
    double sum = 0.0;
    for (float x : img) {
      ASSERT_TRUE(std::isfinite(x));
      sum += x;
    }
    EXPECT_GT(sum, 0.0) << mode;
  }
  // --size overrides the file's size; the cloth and the plane render too.
  writeFile("cloth.json", R"({"mesh": "cloth", "lights": [{"elevation": 45, "azimuth": 30}]})");
  CliResult r = lobe("render " + path("p.lobe") + " --scene " + path("cloth.json") +
                     " --size 40x30 -o " + path("cloth.png"));
  EXPECT_EQ(r.code, 0) << r.err;
  writeFile("plane.json", R"({"mesh": "plane"})");
  r = lobe("render " + path("p.lobe") + " --scene " + path("plane.json") + " -o " +
           path("plane.exr"));
  EXPECT_EQ(r.code, 0) << r.err;
}

TEST_F(RenderCli, BadScenesAndUsageExitWithCode2NamingTheProblem) {
  struct Case {
    std::string json, mentions;
  };
  const std::vector<Case> cases = {
      {R"({"mesh": "sphere", "camera": {"fob": 30}})", "camera.fob"},
      {R"({"mesh": "teapot"})", "mesh"},
      {R"({"lightz": []})", "lightz"},
      {R"({"lights": [{"direction": [0, 1]}]})", "lights[0].direction"},
      {R"({"lights": [{"elevation": 10}]})", "lights[0]"},
      {R"({"size": [0, 10]})", "size"},
      {R"({"mode": "fast"})", "mode"},
      {R"({"tiling": "x"})", "tiling"},
      {R"({"mesh": )", "scene.json"},
  };
  for (const Case& c : cases) {
    writeFile("scene.json", c.json);
    const CliResult r = lobe("render " + path("p.lobe") + " --scene " + path("scene.json") +
                             " -o " + path("x.exr"));
    EXPECT_EQ(r.code, 2) << c.json;
    EXPECT_NE(r.err.find(c.mentions), std::string::npos) << c.json << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;  // one line
    EXPECT_FALSE(fs::exists(path("x.exr")));
  }
  const std::string p = path("p.lobe");
  EXPECT_EQ(lobe("render " + p + " -o " + path("x.exr")).code, 2);  // neither slice nor scene
  EXPECT_EQ(lobe("render " + p + " --light 10,0 --view 0,0 --mode fast -o x.exr").code, 2);
  EXPECT_EQ(lobe("render " + p + " --light 10,0 --view 0,0 --level 9 -o x.exr").code, 2);
  EXPECT_EQ(lobe("render " + p + " --light 10,0 --view 0,0 --size 3 -o x.exr").code, 2);
  EXPECT_EQ(lobe("render " + p + " --light 10,0 --view 0,0 --backend cpu --mode raw -o x.exr").code,
            2);
  writeFile("ok.json", R"({"mesh": "plane"})");
  EXPECT_EQ(lobe("render " + p + " --scene " + path("ok.json") + " --backend cpu -o x.exr").code,
            2);
  EXPECT_EQ(lobe("render " + p + " --scene " + path("ok.json") + " --light 1,2 -o x.exr").code, 2);
  EXPECT_EQ(lobe("render " + path("missing.lobe") + " --light 10,0 --view 0,0 -o x.exr").code, 2);
}

// ---- section 6.3's coordinate map S --------------------------------------------------

// The surface through S is made of the sample's texels only: at one pixel per
// surface texel, a measured pair's slice through S shows at every pixel exactly
// the pixel of the sample's own slice at S's texel (the same stored parameters,
// the same evaluation: no blend, since the trilinear weights are 1 and 0 at texel
// centres), and a minified surface stays finite and in the sample's range.
TEST_F(RenderCli, SynthesizedSlicesAreBuiltFromTheSamplesTexelsOnly) {
  const std::string common = path("p.lobe") + " --light 30,60 --view 45,40";  // a UBO2003 pair
  ASSERT_EQ(lobe("render " + common + " -o " + path("sample.exr")).code, 0);
  const CliResult r = lobe("render " + common + " --synthesize 96x80 -o " + path("surface.exr"));
  ASSERT_EQ(r.code, 0) << r.err;
  int sw = 0, sh = 0, w = 0, h = 0;
  const std::vector<float> sample = readImage(path("sample.exr"), sw, sh);
  const std::vector<float> surface = readImage(path("surface.exr"), w, h);
  ASSERT_EQ(w, 96);
  ASSERT_EQ(h, 80);
  // The same map, rebuilt here as the CLI builds it.
  const Project project = loadProject(path("p.lobe"));
  const ParameterMips mips = ParameterMips::fromProject(project);
  synth::SynthesisSettings settings;
  settings.width = 96;
  settings.height = 80;
  const synth::CoordinateMap map = synth::synthesizeCoordinates(
      synth::appearanceFeatures(mips.layout(), 32, 32, mips.mip(0).params.data()), settings);
  int exact = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = (std::size_t(y) * w + x) * 3;
      const std::size_t j = (std::size_t(map.y(x, y)) * sw + map.x(x, y)) * 3;
      bool same = true;
      for (int c = 0; c < 3; ++c) same = same && surface[i + c] == sample[j + c];
      exact += same;
    }
  EXPECT_EQ(exact, w * h) << "pixels equal to their sample texel's";
  // Not the sample tiled: S moves texels.
  const CliResult t = lobe("render " + common + " --tile 96x80 -o " + path("tiled.exr"));
  ASSERT_EQ(t.code, 0) << t.err;
  const std::vector<float> tiled = readImage(path("tiled.exr"), w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(tiled[(std::size_t(y) * w + x) * 3 + c],
                  sample[(std::size_t(y % 32) * 32 + x % 32) * 3 + c]);
  EXPECT_NE(tiled, surface);
  // Minified (2.4 surface texels per pixel) and in a scene: finite, within the sample's range.
  float hi = 0.0f;
  for (float v : sample) hi = std::max(hi, v);
  ASSERT_EQ(
      lobe("render " + common + " --synthesize 96x80 --size 40x33 -o " + path("small.exr")).code,
      0);
  for (float v : readImage(path("small.exr"), w, h)) {
    ASSERT_TRUE(std::isfinite(v));
    EXPECT_LE(v, hi * 1.001f);
  }
  writeFile("plane.json", R"({"mesh": "plane", "tiling": 2, "size": [64, 48]})");
  const CliResult scene = lobe("render " + path("p.lobe") + " --scene " + path("plane.json") +
                               " --synthesize 64x64 -o " + path("scene.exr"));
  ASSERT_EQ(scene.code, 0) << scene.err;
  for (float v : readImage(path("scene.exr"), w, h)) ASSERT_TRUE(std::isfinite(v));
}

TEST_F(RenderCli, BadSynthesisFlagsExitWithCode2InOneLine) {
  const std::string p = path("p.lobe") + " --light 10,0 --view 0,0 ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--synthesize 0x5", "--synthesize expects WxH (1..16384 each), got '0x5'"},
      {"--synthesize 64", "--synthesize expects WxH"},
      {"--synthesize 20000x4", "--synthesize expects WxH"},
      {"--tile 4x-1", "--tile expects WxH"},
      {"--synthesize 8x8 --tile 8x8", "not both"},
      {"--synthesize 8x8 --seed x", "--seed expects a non-negative integer"},
      {"--seed 3", "--seed needs --synthesize"},
      {"--synthesize 8x8 --backend cpu", "--backend gl"},
      {"--synthesize 8x8 --mode raw", "not --mode raw"},
      {"--synthesize 8x8 --level 2", "leave out --level"},
  };
  for (const auto& [flags, message] : cases) {
    const CliResult r = lobe("render " + p + flags + " -o " + path("x.exr"));
    EXPECT_EQ(r.code, 2) << flags;
    EXPECT_NE(r.err.find(message), std::string::npos) << flags << " -> " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(path("x.exr")));
  }
}

}  // namespace
}  // namespace lobe::gpu
