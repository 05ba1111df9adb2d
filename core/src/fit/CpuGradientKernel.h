#pragma once
// The CPU gradient kernel of CpuGradientBackend: per texel, E_err of Eq. (10) with its
// gradient, and the mu normal equations, in float or double SIMD lanes over the bound
// data. Private to core/src/fit and included only by CpuGradientBackend.cpp, whose
// calls instantiate it: in that one translation unit, with internal linkage, the
// kernel is inlined and vectorised together with its callers.
//
// How the kernel is laid out, and why.
//
// Samples go in SIMD blocks of W lanes: GCC vector extensions as wide as one register
// of the target (AVX-512: 16 floats or 8 doubles; AVX2: 8 or 4; SSE2: 4 or 2).
// Blocks are grouped in chunks of kChunkBlocks, and each chunk takes two passes:
//
//  1. Forward, one block at a time, everything in registers: psi_n (Eq. 12), the lobe
//     exponents and G_j (Eq. 4), rho^ and the weighted residuals (Eq. 10),
//     dE/d(exponent_j), dE/dpsi_n and the alpha gradient. psi, G_j, the residuals and
//     dE/d(exponent_j) are stored for pass 2; the chunk stays in L1.
//  2. Reductions, one lobe at a time over the chunk, with that lobe's sums (mu,
//     lambda, centre) in registers.
//
// What the previous version (one auto-vectorised loop per quantity) ran into:
//  - Denormals. exp(-87) = 1.6e-38 is the fastExp floor, and its products with
//    residuals are denormal floats: each SIMD operation on one costs a microcode
//    assist. That alone made the float kernel slower than the double one (flushing
//    denormals to zero halved its time); the kernel now runs with denormals
//    flushed to zero (DenormalsAreZero in CpuGradientBackend.cpp).
//  - GCC left the psi loop scalar (std::sqrt may set errno, so it branches) and the
//    exp loop scalar (std::min through references, floorf), and used 256-bit
//    vectors elsewhere (its -march=native tuning prefers them for auto-vectorisation),
//    with every intermediate streamed through memory.
//
// FLOPs are counted beside each step, per sample, as mathematical operations: a
// fused multiply-add is 2, exp is 1 and 1/sqrt is 2 (sqrt and divide), whatever
// instructions implement them. flopsPerEvaluation adds them up.
//
// Sums over samples are lane-wise, in the kernel's precision, over one chunk
// (kChunkBlocks terms per lane); each chunk's sums are then added into double lanes,
// so long K does not lose precision.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <new>
#include <vector>

#include "SimdLanes.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/model/ModelConstants.h"

namespace lobe {

// 64-byte aligned storage, so every SIMD block of the bound data is one cache line.
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  static constexpr std::align_val_t kAlign{64};
  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), kAlign)); }
  void deallocate(T* q, std::size_t) { ::operator delete(q, kAlign); }
  bool operator==(const CacheLineAllocator&) const { return true; }
};
template <class T>
using AlignedVector = std::vector<T, CacheLineAllocator<T>>;

// The bound data, transposed to structure-of-arrays and padded to whole SIMD
// blocks: directions and weights per pair, and rho per texel and channel.
// Padding pairs have weight 0, so they add exactly nothing to E or its gradient.
struct CpuGradientBackend::Data {
  int K = 0;   // measured pairs
  int Kp = 0;  // K rounded up to whole blocks of kBlock floats
  AlignedVector<float> lx, ly, lz, vx, vy, vz, w;
  AlignedVector<float> rho;  // texel-major: [t][c][Kp]
  const float* rhoOf(int texel, int c) const {
    return rho.data() + (std::size_t(texel) * 3 + c) * std::size_t(Kp);
  }
};

namespace {

using Data = CpuGradientBackend::Data;

constexpr int kBlock = 16;  // padding unit: one block of float lanes
// Blocks per chunk: with AVX-512 floats, 256 samples as before (28 KiB of L1 for J = 8,
// Np = 3), each lane summing 16 of them. 32 blocks measured 3 % faster, but the end-to-end
// recovery test (TexelFitter.RecoversKnownLobesFromTheInitialGuess) is sensitive to the
// summation order: its seed 1 then settles in a local minimum at 0.005 %, as it also does
// with the previous kernel at 1024-sample chunks.
constexpr int kChunkBlocks = 16;
constexpr int kLobesAtOnce = 4;  // lobes whose exps are interleaved (see lobesOfBlock)
constexpr int kMaxVariates = 8;  // FitSettings::validate() allows Np in 1..8

static_assert(kBlock % Lanes<float>::W == 0 && kBlock % Lanes<double>::W == 0,
              "the padding must give whole blocks in both precisions");

// One texel's parameters, unpacked into the kernel's precision.
template <class T>
struct Unpacked {
  int J, Np;
  std::vector<T> mu, xh, invNorm, lambda, alpha;
  std::vector<T> twoMu;     // 2 mu_jc: dE/drho^_c = 2 w r_c
  std::vector<T> lambdaXh;  // lambda_jn xiHat_jn: d(exponent_j)/dpsi_n
  Unpacked(const ParameterLayout& L, const double* x)
      : J(L.J),
        Np(L.Np),
        mu(3 * J),
        xh(3 * J * Np),
        invNorm(J * Np),
        lambda(J * Np),
        alpha(2 * Np),
        twoMu(3 * J),
        lambdaXh(3 * J * Np) {
    for (int j = 0; j < J; ++j) {
      for (int c = 0; c < 3; ++c) {
        mu[3 * j + c] = T(x[L.mu(j, c)]);
        twoMu[3 * j + c] = T(2 * x[L.mu(j, c)]);
      }
      for (int n = 0; n < Np; ++n) {
        const double* xi = x + L.xi(j, n);
        const double norm = std::max(std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]),
                                     model::kCentreNormMin);
        const double lam = x[L.lambda(j, n)];
        for (int a = 0; a < 3; ++a) {
          xh[3 * (j * Np + n) + a] = T(xi[a] / norm);
          lambdaXh[3 * (j * Np + n) + a] = T(lam * xi[a] / norm);
        }
        invNorm[j * Np + n] = T(1.0 / norm);
        lambda[j * Np + n] = T(lam);
      }
    }
    for (int i = 0; i < 2 * Np; ++i) alpha[i] = T(x[L.alphaOffset() + i]);
  }
};

// Per-thread scratch: one chunk of per-sample values, [row][block].
template <class T>
struct Scratch {
  using V = Vec<T>;
  std::vector<V> psi;  // rows 3 n + a: component a of psi_n
  std::vector<V> G;    // rows j: lobe values G_j
  std::vector<V> RG;   // rows j: dE/d(exponent_j); first the live G_j (see lobesOfBlock)
  std::vector<V> r;    // rows c: weighted residuals w (rho^ - rho)
  void resize(int J, int Np) {
    psi.resize(std::size_t(3 * Np) * kChunkBlocks);
    G.resize(std::size_t(J) * kChunkBlocks);
    RG.resize(std::size_t(J) * kChunkBlocks);
    r.resize(3 * kChunkBlocks);
  }
};

// Double lane totals of one evaluation: each chunk's lane sums are added here, and
// the lanes are added up at the end.
struct Totals {
  Wide E{};
  std::vector<Wide> mu, lambda, S, alpha;  // S: sum of dE/d(exponent) psi, per centre
  Totals(int J, int Np) : mu(3 * J), lambda(J * Np), S(3 * J * Np), alpha(2 * Np) {}
};

// psi_n of Eq. (12) for one block, with the guard of ModelConstants.h.
template <class T, int NP>
struct PsiBlock {
  Vec<T> x[NP], y[NP], z[NP];
  Vec<T> invS[NP];  // 1 / sqrt(|u|^2 + eps^2)
};

// Per sample and variate: 9 (u) + 6 (s^2) + 2 (1/sqrt) + 3 = 20 FLOPs.
template <class T, int NP>
[[gnu::always_inline]] inline PsiBlock<T, NP> psiOfBlock(const Unpacked<T>& p, const Vec<T> (&l)[3],
                                                         const Vec<T> (&v)[3]) {
  using V = Vec<T>;
  const T eps2 = T(model::kPsiEpsilon * model::kPsiEpsilon);
  PsiBlock<T, NP> psi;
  for (int n = 0; n < NP; ++n) {
    const T a1 = p.alpha[2 * n], a2 = p.alpha[2 * n + 1];
    const V ux = a1 * l[0] + a2 * v[0], uy = a1 * l[1] + a2 * v[1], uz = a1 * l[2] + a2 * v[2];
    // Sums are written as chains of FMAs: without -ffast-math GCC keeps the order
    // written, and (a*b + c*d) + e would cost an extra add.
    V s2 = uz * uz + eps2;
    s2 = uy * uy + s2;
    s2 = ux * ux + s2;
    const V is = Lanes<T>::rsqrt(s2);
    psi.x[n] = ux * is;
    psi.y[n] = uy * is;
    psi.z[n] = uz * is;
    psi.invS[n] = is;
  }
  return psi;
}

// Eq. (4) with Eq. (1) for lobes [j, j + U) of one block: exponent_j = sum_n lambda_jn
// (psi_n . xiHat_jn - 1), capped; G_j goes to G, the live G_j (zero above the cap, where
// the lobe is constant and has no gradient in xi, lambda or alpha) to RG, and the
// lobes into rho^ of Eq. (8)/(11). One exp is a chain of 15 dependent operations;
// U lobes at once keep U chains in flight (4 measured 6 % faster than 1).
// Per sample and lobe: 8 Np - 1 (exponent) + 1 (cap) + 1 (exp) + 6 (rho^) FLOPs.
// Stride: the distance of the rows of G and RG in blocks.
template <int U, class T, int NP, int Stride = kChunkBlocks>
[[gnu::always_inline]] inline void lobesOfBlock(const Unpacked<T>& p, const PsiBlock<T, NP>& psi,
                                                int j, Vec<T>* G, Vec<T>* RG, Vec<T> (&rhoHat)[3]) {
  using V = Vec<T>;
  using S = Lanes<T>;
  const V eMax = V{} + T(model::kExponentMax), expMin = V{} + S::kExpMin;
  V e[U], g[U];
  for (int u = 0; u < U; ++u) {
    const T* xh = p.xh.data() + 3 * (j + u) * NP;
    const T* lam = p.lambda.data() + (j + u) * NP;
    V dMinus1[NP];  // one FMA chain per variate
    for (int n = 0; n < NP; ++n) {
      dMinus1[n] = psi.x[n] * xh[3 * n] - T(1);
      dMinus1[n] = psi.y[n] * xh[3 * n + 1] + dMinus1[n];
      dMinus1[n] = psi.z[n] * xh[3 * n + 2] + dMinus1[n];
    }
    e[u] = dMinus1[0] * lam[0];
    for (int n = 1; n < NP; ++n) e[u] = dMinus1[n] * lam[n] + e[u];
    g[u] = S::max(S::min(e[u], eMax), expMin);  // the cap, and fastExp's floor
  }
  S::expInRange(g);
  for (int u = 0; u < U; ++u) {
    G[(j + u) * Stride] = g[u];
    RG[(j + u) * Stride] = e[u] <= eMax ? g[u] : V{};
    for (int c = 0; c < 3; ++c) rhoHat[c] = p.mu[3 * (j + u) + c] * g[u] + rhoHat[c];
  }
}

struct Wanted {
  bool mu, xi, lambda, alpha;
  bool nonlinear() const { return xi || lambda || alpha; }
};

// Pass 1 over blocks [0, nb) of the chunk that starts at sample `base`.
template <class T, int NP>
void forwardChunk(const Data& d, const Unpacked<T>& p, const float* const rho[3], int base, int nb,
                  Wanted want, Scratch<T>& s, Totals& t) {
  using V = Vec<T>;
  using S = Lanes<T>;
  constexpr int W = S::W;
  const int J = p.J;
  V sumE{}, sumAL[NP]{}, sumAV[NP]{};
  for (int b = 0; b < nb; ++b) {
    const int k = base + b * W;
    const V l[3] = {S::load(d.lx.data() + k), S::load(d.ly.data() + k), S::load(d.lz.data() + k)};
    const V v[3] = {S::load(d.vx.data() + k), S::load(d.vy.data() + k), S::load(d.vz.data() + k)};
    const PsiBlock<T, NP> psi = psiOfBlock<T, NP>(p, l, v);
    for (int n = 0; n < NP; ++n) {
      s.psi[(3 * n) * kChunkBlocks + b] = psi.x[n];
      s.psi[(3 * n + 1) * kChunkBlocks + b] = psi.y[n];
      s.psi[(3 * n + 2) * kChunkBlocks + b] = psi.z[n];
    }

    V rhoHat[3] = {};
    int j = 0;
    for (; j + kLobesAtOnce <= J; j += kLobesAtOnce)
      lobesOfBlock<kLobesAtOnce>(p, psi, j, s.G.data() + b, s.RG.data() + b, rhoHat);
    for (; j < J; ++j) lobesOfBlock<1>(p, psi, j, s.G.data() + b, s.RG.data() + b, rhoHat);

    // Eq. (10): r_c = w (rho^_c - rho_c), E += r_c (rho^_c - rho_c): 4 FLOPs per channel.
    const V w = S::load(d.w.data() + k);
    V r[3];
    for (int c = 0; c < 3; ++c) {
      const V diff = rhoHat[c] - S::load(rho[c] + k);
      r[c] = w * diff;
      sumE = r[c] * diff + sumE;
      s.r[c * kChunkBlocks + b] = r[c];
    }
    if (!want.nonlinear()) continue;

    // dE/d(exponent_j) = 2 sum_c r_c mu_jc G_j, zero above the cap: 6 FLOPs per lobe.
    // dE/dpsi_n = sum_j dE/d(exponent_j) lambda_jn xiHat_jn: 6 FLOPs per lobe and variate.
    V qx[NP]{}, qy[NP]{}, qz[NP]{};
    V* RG = s.RG.data() + b;
    for (int i = 0; i < J; ++i, RG += kChunkBlocks) {
      const T* m = p.twoMu.data() + 3 * i;
      *RG = (m[0] * r[0] + m[1] * r[1] + m[2] * r[2]) * *RG;
      if (!want.alpha) continue;
      const T* c = p.lambdaXh.data() + 3 * i * NP;
      for (int n = 0; n < NP; ++n) {
        qx[n] = *RG * c[3 * n] + qx[n];
        qy[n] = *RG * c[3 * n + 1] + qy[n];
        qz[n] = *RG * c[3 * n + 2] + qz[n];
      }
    }
    if (!want.alpha) continue;
    // dE/dalpha through dpsi/du = (I - psi psi^T) / s, u = alpha_1 l + alpha_2 v:
    // 26 FLOPs per variate.
    for (int n = 0; n < NP; ++n) {
      const V qp = qx[n] * psi.x[n] + qy[n] * psi.y[n] + qz[n] * psi.z[n];
      const V gx = psi.invS[n] * (qx[n] - psi.x[n] * qp);
      const V gy = psi.invS[n] * (qy[n] - psi.y[n] * qp);
      const V gz = psi.invS[n] * (qz[n] - psi.z[n] * qp);
      sumAL[n] = gx * l[0] + sumAL[n];
      sumAL[n] = gy * l[1] + sumAL[n];
      sumAL[n] = gz * l[2] + sumAL[n];
      sumAV[n] = gx * v[0] + sumAV[n];
      sumAV[n] = gy * v[1] + sumAV[n];
      sumAV[n] = gz * v[2] + sumAV[n];
    }
  }
  t.E += widened(sumE);
  if (!want.alpha) return;
  for (int n = 0; n < NP; ++n) {
    t.alpha[2 * n] += widened(sumAL[n]);
    t.alpha[2 * n + 1] += widened(sumAV[n]);
  }
}

// Pass 2: per lobe, dE/dmu_jc = 2 sum r_c G_j (6 FLOPs per lobe) and, per variate,
// sum dE/d(exponent_j) (psi . xiHat - 1) for lambda and sum dE/d(exponent_j) psi for
// the centre: 6 (dot - 1) + 2 + 6 = 14 FLOPs per lobe and variate.
template <class T, int NP, bool kMu, bool kNonlinear>
void reduceChunk(const Unpacked<T>& p, int nb, const Scratch<T>& s, Totals& t) {
  using V = Vec<T>;
  for (int j = 0; j < p.J; ++j) {
    const T* xh = p.xh.data() + 3 * j * NP;
    V m0{}, m1{}, m2{};
    V sl[NP]{}, sx[NP]{}, sy[NP]{}, sz[NP]{};
    for (int b = 0; b < nb; ++b) {
      if constexpr (kMu) {
        const V G = s.G[j * kChunkBlocks + b];
        m0 = s.r[b] * G + m0;
        m1 = s.r[kChunkBlocks + b] * G + m1;
        m2 = s.r[2 * kChunkBlocks + b] * G + m2;
      }
      if constexpr (kNonlinear) {
        const V RG = s.RG[j * kChunkBlocks + b];
        for (int n = 0; n < NP; ++n) {
          const V px = s.psi[(3 * n) * kChunkBlocks + b],
                  py = s.psi[(3 * n + 1) * kChunkBlocks + b],
                  pz = s.psi[(3 * n + 2) * kChunkBlocks + b];
          V dMinus1 = px * xh[3 * n] - T(1);
          dMinus1 = py * xh[3 * n + 1] + dMinus1;
          dMinus1 = pz * xh[3 * n + 2] + dMinus1;
          sl[n] = RG * dMinus1 + sl[n];
          sx[n] = RG * px + sx[n];
          sy[n] = RG * py + sy[n];
          sz[n] = RG * pz + sz[n];
        }
      }
    }
    if constexpr (kMu) {
      t.mu[3 * j] += widened(T(2) * m0);
      t.mu[3 * j + 1] += widened(T(2) * m1);
      t.mu[3 * j + 2] += widened(T(2) * m2);
    }
    if constexpr (kNonlinear) {
      for (int n = 0; n < NP; ++n) {
        const int jn = j * NP + n;
        t.lambda[jn] += widened(sl[n]);
        t.S[3 * jn] += widened(sx[n]);
        t.S[3 * jn + 1] += widened(sy[n]);
        t.S[3 * jn + 2] += widened(sz[n]);
      }
    }
  }
}

template <class T, int NP>
void reduceChunk(const Unpacked<T>& p, int nb, Wanted want, const Scratch<T>& s, Totals& t) {
  const bool centreOrBandwidth = want.xi || want.lambda;
  if (want.mu && centreOrBandwidth)
    reduceChunk<T, NP, true, true>(p, nb, s, t);
  else if (want.mu)
    reduceChunk<T, NP, true, false>(p, nb, s, t);
  else if (centreOrBandwidth)
    reduceChunk<T, NP, false, true>(p, nb, s, t);
}

template <class T, int NP>
void evaluateTexel(const Data& d, const ParameterLayout& L, const EvalItem& item, BlockMask mask,
                   Scratch<T>& s) {
  const Unpacked<T> p(L, item.x);
  const int J = L.J;
  const bool g = item.g != nullptr;
  const Wanted want{g && mask.has(Block::Mu), g && mask.has(Block::Xi),
                    g && mask.has(Block::Lambda), g && mask.has(Block::Alpha)};
  const float* rho[3] = {d.rhoOf(item.texel, 0), d.rhoOf(item.texel, 1), d.rhoOf(item.texel, 2)};
  constexpr int W = Lanes<T>::W;
  const int chunk = kChunkBlocks * W;

  Totals t(J, NP);
  for (int base = 0; base < d.Kp; base += chunk) {
    const int nb = std::min(chunk, d.Kp - base) / W;
    forwardChunk<T, NP>(d, p, rho, base, nb, want, s, t);
    reduceChunk<T, NP>(p, nb, want, s, t);
  }

  *item.f = laneSum(t.E);
  if (!g) return;
  double* out = item.g;
  if (want.mu)
    for (int i = 0; i < 3 * J; ++i) out[L.muOffset() + i] = laneSum(t.mu[i]);
  if (want.lambda)
    for (int i = 0; i < J * NP; ++i) out[L.lambdaOffset() + i] = laneSum(t.lambda[i]);
  if (want.xi)
    for (int jn = 0; jn < J * NP; ++jn) {
      // dE/dxi = lambda (I - xiHat xiHat^T) S / |xi|, S = sum dE/d(exponent) psi.
      const double S[3] = {laneSum(t.S[3 * jn]), laneSum(t.S[3 * jn + 1]),
                           laneSum(t.S[3 * jn + 2])};
      const double xh[3] = {p.xh[3 * jn], p.xh[3 * jn + 1], p.xh[3 * jn + 2]};
      const double dot = S[0] * xh[0] + S[1] * xh[1] + S[2] * xh[2];
      const double scale = double(p.lambda[jn]) * double(p.invNorm[jn]);
      for (int a = 0; a < 3; ++a) out[L.xiOffset() + 3 * jn + a] = scale * (S[a] - xh[a] * dot);
    }
  if (want.alpha)
    for (int i = 0; i < 2 * NP; ++i) out[L.alphaOffset() + i] = laneSum(t.alpha[i]);
}

// The mu normal equations: A = G^T W G, B = G^T W rho, from the same forward pass
// (its residuals unused). Per chunk, w G_j goes into the RG rows.
template <class T, int NP>
void muSystemTexel(const Data& d, const ParameterLayout& L, const MuSystemItem& item,
                   Scratch<T>& s) {
  using V = Vec<T>;
  const Unpacked<T> p(L, item.x);
  const int J = L.J;
  const float* rho[3] = {d.rhoOf(item.texel, 0), d.rhoOf(item.texel, 1), d.rhoOf(item.texel, 2)};
  constexpr int W = Lanes<T>::W;
  const int chunk = kChunkBlocks * W;
  std::vector<double> A(J * J, 0.0), B(J * 3, 0.0);
  Totals unused(0, 0);  // the forward pass also sums E
  for (int base = 0; base < d.Kp; base += chunk) {
    const int nb = std::min(chunk, d.Kp - base) / W;
    forwardChunk<T, NP>(d, p, rho, base, nb, Wanted{}, s, unused);
    for (int j = 0; j < J; ++j)
      for (int b = 0; b < nb; ++b)
        s.RG[j * kChunkBlocks + b] =
            Lanes<T>::load(d.w.data() + base + b * W) * s.G[j * kChunkBlocks + b];
    for (int j = 0; j < J; ++j) {
      const V* wG = s.RG.data() + j * kChunkBlocks;
      for (int jj = j; jj < J; ++jj) {
        const V* G = s.G.data() + jj * kChunkBlocks;
        V a{};
        for (int b = 0; b < nb; ++b) a = wG[b] * G[b] + a;
        A[j * J + jj] += laneSum(widened(a));
      }
      for (int c = 0; c < 3; ++c) {
        V bc{};
        for (int b = 0; b < nb; ++b) bc = wG[b] * Lanes<T>::load(rho[c] + base + b * W) + bc;
        B[j * 3 + c] += laneSum(widened(bc));
      }
    }
  }
  for (int j = 0; j < J; ++j)
    for (int jj = 0; jj < J; ++jj) item.A[j * J + jj] = jj >= j ? A[j * J + jj] : A[jj * J + j];
  std::copy(B.begin(), B.end(), item.B);
}

}  // namespace
}  // namespace lobe
