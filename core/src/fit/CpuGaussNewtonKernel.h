#pragma once
// The Gauss-Newton matrix J^T J of E_err (Eq. 10) in the CPU gradient kernel's SIMD
// lanes (CpuGradientKernel.h): the polish's matrix (TexelPolish.cpp) from every s-th
// pair, in float or double lanes. Private to core/src/fit, included only by
// CpuGradientBackend.cpp after CpuGradientKernel.h.
//
// The matrix has the structure of GaussNewtonSystem.cpp (GaussNewtonBlocks): per pair,
// the channel-free lobe-local rows d (centres and bandwidths of each lobe), the lobe
// rows sqrt(w) G_j (Eq. 4), the per-channel alpha rows a_c and, for the alpha-local
// block, b_j = sum_c mu_jc a_c. The kernel forms these rows for one chunk of pairs,
// [row][block] in scratch, in one pass per block with everything in registers (psi of
// Eq. 12, the lobes of lobesOfBlock), and then every block of J^T J is a product of
// two sets of rows: 4 x 4 tiles of dot products over the chunk's blocks, lane-wise in
// the kernel's precision (kGnChunkBlocks terms per lane), each tile's lanes summed in
// double into the block. No residual enters J^T J, so rho is not read.
//
// Against the double assembly of GaussNewtonSystem.cpp (Eigen rank updates over
// per-pair scalar rows) this is the same number of products, in 16 float lanes
// instead of 8 double ones, and the per-pair rows (8 exps, Np psi) vectorised.

#include <algorithm>
#include <cmath>
#include <vector>

#include "CpuGradientKernel.h"
#include "lobe/fit/GaussNewtonSystem.h"

namespace lobe {

// Every s-th pair of the bound data, padded to whole blocks: the subsample of the
// Gauss-Newton matrix. Formed on the first call with a stride after a bind.
struct CpuGradientBackend::Subsample {
  int stride = 0;  // 0: not formed since the last bind
  int K = 0, Kp = 0;
  AlignedVector<float> lx, ly, lz, vx, vy, vz, sw;  // sw: sqrt of the pair's weight
};

namespace {

using Subsample = CpuGradientBackend::Subsample;

// Blocks per chunk of the Gauss-Newton rows: at stride 8 on 81 x 81 pairs (821 pairs,
// 52 blocks of 16 floats) two chunks. The scratch of J = 8, Np = 3 is 170 rows of
// kGnChunkBlocks blocks (348 KiB in float), within L2.
constexpr int kGnChunkBlocks = 32;

void formSubsample(const Data& d, int stride, Subsample& s) {
  if (s.stride == stride) return;
  s.stride = stride;
  s.K = (d.K + stride - 1) / stride;
  s.Kp = (s.K + kBlock - 1) / kBlock * kBlock;
  // Padding pairs: l = v = z with weight 0, as in the bound data.
  for (auto* v : {&s.lx, &s.ly, &s.vx, &s.vy, &s.sw}) v->assign(s.Kp, 0.0f);
  for (auto* v : {&s.lz, &s.vz}) v->assign(s.Kp, 1.0f);
  for (int i = 0; i < s.K; ++i) {
    const int k = i * stride;
    s.lx[i] = d.lx[k];
    s.ly[i] = d.ly[k];
    s.lz[i] = d.lz[k];
    s.vx[i] = d.vx[k];
    s.vy[i] = d.vy[k];
    s.vz[i] = d.vz[k];
    s.sw[i] = std::sqrt(d.w[k]);
  }
}

// Per-thread scratch: the rows of one chunk, [row][block], and the blocks' sums.
template <class T>
struct GnScratch {
  std::vector<Vec<T>> rows;
  GaussNewtonBlocks sums;
  // Row offsets: d (J 4 Np rows, lobe-major, per variate the centre's 3 then the
  // bandwidth), sqrt(w) G_j (J), the live sqrt(w) G_j (J; zero above the cap),
  // a_c (3 x 2 Np, channel-major) and b_j (J x 2 Np, lobe-major).
  int J = 0, Np = 0, nLocal = 0, nAlpha = 0;
  int d0 = 0, g0 = 0, live0 = 0, a0 = 0, b0 = 0, count = 0;
  void resize(int j, int np) {
    J = j;
    Np = np;
    nLocal = 4 * Np * J;
    nAlpha = 2 * Np;
    d0 = 0;
    g0 = d0 + nLocal;
    live0 = g0 + J;
    a0 = live0 + J;
    b0 = a0 + 3 * nAlpha;
    count = b0 + J * nAlpha;
    rows.resize(std::size_t(count) * kGnChunkBlocks);
  }
  const Vec<T>* row(int r) const { return rows.data() + std::size_t(r) * kGnChunkBlocks; }
};

// out[r * ld + c] += sum over the chunk of X_r Y_c, for R x C rows from X and Y.
template <class T, int R, int C>
[[gnu::always_inline]] inline void productTile(const Vec<T>* X, const Vec<T>* Y, int nb,
                                               double* out, int ld) {
  using V = Vec<T>;
  V acc[R][C] = {};
  for (int b = 0; b < nb; ++b) {
    V x[R], y[C];
    for (int r = 0; r < R; ++r) x[r] = X[r * kGnChunkBlocks + b];
    for (int c = 0; c < C; ++c) y[c] = Y[c * kGnChunkBlocks + b];
    for (int r = 0; r < R; ++r)
      for (int c = 0; c < C; ++c) acc[r][c] = x[r] * y[c] + acc[r][c];
  }
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) out[r * ld + c] += laneSum(widened(acc[r][c]));
}

// out (nx x ny, row major, leading dimension ld) += X^T Y over the chunk, for the nx
// rows from X and the ny from Y. lower: X and Y are the same rows, and only the
// tiles on and below the diagonal are formed (the rest of out is left as it is).
template <class T>
void products(const Vec<T>* X, int nx, const Vec<T>* Y, int ny, int nb, double* out, int ld,
              bool lower) {
  constexpr int S = kGnChunkBlocks;
  int r = 0;
  for (; r + 4 <= nx; r += 4) {
    const int cEnd = lower ? r + 4 : ny;
    int c = 0;
    for (; c + 4 <= cEnd; c += 4)
      productTile<T, 4, 4>(X + r * S, Y + c * S, nb, out + r * ld + c, ld);
    for (; c < cEnd; ++c) productTile<T, 4, 1>(X + r * S, Y + c * S, nb, out + r * ld + c, ld);
  }
  for (; r < nx; ++r) {
    const int cEnd = lower ? r + 1 : ny;
    int c = 0;
    for (; c + 4 <= cEnd; c += 4)
      productTile<T, 1, 4>(X + r * S, Y + c * S, nb, out + r * ld + c, ld);
    for (; c < cEnd; ++c) productTile<T, 1, 1>(X + r * S, Y + c * S, nb, out + r * ld + c, ld);
  }
}

// The rows of blocks [0, nb) of the chunk at subsample pair `base`.
template <class T, int NP>
void gaussNewtonRows(const Subsample& d, const Unpacked<T>& p, int base, int nb, GnScratch<T>& s) {
  using V = Vec<T>;
  using S = Lanes<T>;
  constexpr int W = S::W, C = kGnChunkBlocks;
  const int J = p.J;
  V* rows = s.rows.data();
  for (int b = 0; b < nb; ++b) {
    const int k = base + b * W;
    const V l[3] = {S::load(d.lx.data() + k), S::load(d.ly.data() + k), S::load(d.lz.data() + k)};
    const V v[3] = {S::load(d.vx.data() + k), S::load(d.vy.data() + k), S::load(d.vz.data() + k)};
    const V sw = S::load(d.sw.data() + k);
    const PsiBlock<T, NP> psi = psiOfBlock<T, NP>(p, l, v);  // Eq. (12)
    V rhoHat[3] = {};                                        // unused
    V* G = rows + s.g0 * C + b;
    V* live = rows + s.live0 * C + b;
    int j = 0;
    for (; j + kLobesAtOnce <= J; j += kLobesAtOnce)
      lobesOfBlock<kLobesAtOnce, T, NP, C>(p, psi, j, G, live, rhoHat);  // Eq. (4)
    for (; j < J; ++j) lobesOfBlock<1, T, NP, C>(p, psi, j, G, live, rhoHat);

    // Per lobe: d (the residual's derivatives in the lobe's centres and bandwidths,
    // per unit mu) and A_j (in alpha), through dE_j/d(exponent) = sqrt(w) G_j.
    V a[3][2 * NP] = {};
    for (j = 0; j < J; ++j) {
      const V g = sw * G[j * C];
      G[j * C] = g;
      const V lv = sw * live[j * C];
      const T* xh = p.xh.data() + 3 * j * NP;
      const T* lam = p.lambda.data() + j * NP;
      const T* inv = p.invNorm.data() + j * NP;
      V* dRow = rows + (s.d0 + 4 * NP * j) * C + b;
      V A[2 * NP];
      for (int n = 0; n < NP; ++n) {
        const V dot = psi.x[n] * xh[3 * n] + psi.y[n] * xh[3 * n + 1] + psi.z[n] * xh[3 * n + 2];
        // d exponent / d xi = lambda (I - xiHat xiHat^T) psi / |xi|.
        const V f = lv * (lam[n] * inv[n]);
        dRow[(4 * n) * C] = (psi.x[n] - xh[3 * n] * dot) * f;
        dRow[(4 * n + 1) * C] = (psi.y[n] - xh[3 * n + 1] * dot) * f;
        dRow[(4 * n + 2) * C] = (psi.z[n] - xh[3 * n + 2] * dot) * f;
        dRow[(4 * n + 3) * C] = lv * (dot - T(1));
        // d exponent / d alpha through dpsi/du = (I - psi psi^T) / s.
        const V q = lv * lam[n];
        const V qx = q * xh[3 * n], qy = q * xh[3 * n + 1], qz = q * xh[3 * n + 2];
        const V pq = qx * psi.x[n] + qy * psi.y[n] + qz * psi.z[n];
        const V ux = (qx - psi.x[n] * pq) * psi.invS[n], uy = (qy - psi.y[n] * pq) * psi.invS[n],
                uz = (qz - psi.z[n] * pq) * psi.invS[n];
        A[2 * n] = ux * l[0] + uy * l[1] + uz * l[2];
        A[2 * n + 1] = ux * v[0] + uy * v[1] + uz * v[2];
      }
      for (int c = 0; c < 3; ++c) {
        const T m = p.mu[3 * j + c];
        for (int i = 0; i < 2 * NP; ++i) a[c][i] = m * A[i] + a[c][i];
      }
    }
    for (int c = 0; c < 3; ++c)
      for (int i = 0; i < 2 * NP; ++i) rows[(s.a0 + c * 2 * NP + i) * C + b] = a[c][i];
    // b_j = sum_c mu_jc a_c: the alpha-local block sum_c mu_jc a_c d_j^T is b_j d_j^T.
    for (j = 0; j < J; ++j) {
      const T* m = p.mu.data() + 3 * j;
      for (int i = 0; i < 2 * NP; ++i)
        rows[(s.b0 + j * 2 * NP + i) * C + b] = m[0] * a[0][i] + m[1] * a[1][i] + m[2] * a[2][i];
    }
  }
}

template <class T, int NP>
void gaussNewtonTexel(const Subsample& d, const ParameterLayout& L, const GaussNewtonItem& item,
                      std::span<const int> free, GnScratch<T>& s) {
  const Unpacked<T> p(L, item.x);
  const int J = L.J, nLocal = s.nLocal, nAlpha = s.nAlpha, perLobe = 4 * NP;
  GaussNewtonBlocks& B = s.sums;
  B.resize(J, NP);
  constexpr int W = Lanes<T>::W, C = kGnChunkBlocks;
  const int chunk = C * W;
  for (int base = 0; base < d.Kp; base += chunk) {
    const int nb = std::min(chunk, d.Kp - base) / W;
    gaussNewtonRows<T, NP>(d, p, base, nb, s);
    // Row-major blocks: the Eigen matrices are column major, so each is formed as its
    // transpose (SDD and GG are symmetric, the lower triangle as the upper).
    products<T>(s.row(s.d0), nLocal, s.row(s.d0), nLocal, nb, B.SDD.data(), nLocal, true);
    products<T>(s.row(s.g0), J, s.row(s.g0), J, nb, B.GG.data(), J, true);
    products<T>(s.row(s.d0), nLocal, s.row(s.g0), J, nb, B.GD.data(), J, false);
    for (int c = 0; c < 3; ++c) {
      const Vec<T>* a = s.row(s.a0 + c * nAlpha);
      products<T>(a, nAlpha, a, nAlpha, nb, B.AA.data(), nAlpha, true);
      // AG(i, 3 j + c) = sum a_c,i sqrt(w) G_j: column-major, so out is AG^T's rows.
      for (int jj = 0; jj < J; ++jj)
        products<T>(s.row(s.g0 + jj), 1, a, nAlpha, nb, B.AG.data() + (3 * jj + c) * nAlpha, nAlpha,
                    false);
    }
    for (int j = 0; j < J; ++j)
      products<T>(s.row(s.d0 + j * perLobe), perLobe, s.row(s.b0 + j * nAlpha), nAlpha, nb,
                  B.AD.data() + j * perLobe * nAlpha, nAlpha, false);
  }
  // The strict upper triangles of SDD, GG and AA (column major) hold the sums.
  for (Eigen::MatrixXd* m : {&B.SDD, &B.GG, &B.AA})
    m->triangularView<Eigen::StrictlyLower>() = m->transpose();
  gaussNewtonFromBlocks(L, item.x, B, d.stride, free, item.H);
}

}  // namespace
}  // namespace lobe
