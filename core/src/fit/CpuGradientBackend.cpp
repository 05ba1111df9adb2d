#include "lobe/fit/CpuGradientBackend.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/model/FastExp.h"
#include "lobe/model/ModelConstants.h"

namespace lobe {

// The bound data, transposed to structure-of-arrays so that the sample loops
// vectorise: directions and weights per pair, and rho per texel and channel.
struct CpuGradientBackend::Data {
  int K = 0;
  std::vector<float> lx, ly, lz, vx, vy, vz, w;
  std::vector<float> rho;  // texel-major: [t][c][k]
  const float* rhoOf(int texel, int c) const {
    return rho.data() + (std::size_t(texel) * 3 + c) * std::size_t(K);
  }
};

namespace {

// Samples per chunk: the per-chunk arrays (psi, G, exponents) stay in L1/L2.
constexpr int kChunk = 256;

inline float expOf(float x) {
  return model::fastExp(x);
}
inline double expOf(double x) {
  return std::exp(x);
}

// One texel's parameters, unpacked into the kernel's precision.
template <class T>
struct Unpacked {
  int J, Np;
  std::vector<T> mu, xh, invNorm, lambda, alpha;
  Unpacked(const ParameterLayout& L, const double* x)
      : J(L.J),
        Np(L.Np),
        mu(3 * J),
        xh(3 * J * Np),
        invNorm(J * Np),
        lambda(J * Np),
        alpha(2 * Np) {
    for (int j = 0; j < J; ++j) {
      for (int c = 0; c < 3; ++c) mu[3 * j + c] = T(x[L.mu(j, c)]);
      for (int n = 0; n < Np; ++n) {
        const double* xi = x + L.xi(j, n);
        const double norm = std::max(std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]),
                                     model::kCentreNormMin);
        for (int a = 0; a < 3; ++a) xh[3 * (j * Np + n) + a] = T(xi[a] / norm);
        invNorm[j * Np + n] = T(1.0 / norm);
        lambda[j * Np + n] = T(x[L.lambda(j, n)]);
      }
    }
    for (int i = 0; i < 2 * Np; ++i) alpha[i] = T(x[L.alphaOffset() + i]);
  }
};

// Per-thread scratch for one chunk.
template <class T>
struct Scratch {
  std::vector<T> px, py, pz, inv;  // psi_n per sample, and 1 / sqrt(|u|^2 + eps^2)
  std::vector<T> e, G;             // lobe exponents and values per (j, sample)
  std::vector<T> r;                // weighted residuals w (rho^ - rho) per channel
  std::vector<T> qx, qy, qz;       // dE/dpsi_n per sample (alpha gradient)
  std::vector<T> RG;
  void resize(int J, int Np) {
    const std::size_t pn = std::size_t(Np) * kChunk, jn = std::size_t(J) * kChunk;
    px.resize(pn);
    py.resize(pn);
    pz.resize(pn);
    inv.resize(pn);
    qx.resize(pn);
    qy.resize(pn);
    qz.resize(pn);
    e.resize(jn);
    G.resize(jn);
    r.resize(3 * kChunk);
    RG.resize(kChunk);
  }
};

// psi_n of Eq. (12), with the guard of ModelConstants.h, for samples [base, base + m).
// FLOPs per sample and variate: 6 (u) + 6 (s^2) + 2 (sqrt, div) + 3 = 17.
template <class T>
void computePsi(const CpuGradientBackend::Data& d, const Unpacked<T>& p, int base, int m,
                Scratch<T>& s) {
  const T eps2 = T(model::kPsiEpsilon * model::kPsiEpsilon);
  for (int n = 0; n < p.Np; ++n) {
    const T a1 = p.alpha[2 * n], a2 = p.alpha[2 * n + 1];
    T* px = s.px.data() + n * kChunk;
    T* py = s.py.data() + n * kChunk;
    T* pz = s.pz.data() + n * kChunk;
    T* iv = s.inv.data() + n * kChunk;
    const float *lx = d.lx.data() + base, *ly = d.ly.data() + base, *lz = d.lz.data() + base;
    const float *vx = d.vx.data() + base, *vy = d.vy.data() + base, *vz = d.vz.data() + base;
#pragma omp simd
    for (int i = 0; i < m; ++i) {
      const T ux = a1 * lx[i] + a2 * vx[i], uy = a1 * ly[i] + a2 * vy[i],
              uz = a1 * lz[i] + a2 * vz[i];
      const T is = T(1) / std::sqrt(ux * ux + uy * uy + uz * uz + eps2);
      px[i] = ux * is;
      py[i] = uy * is;
      pz[i] = uz * is;
      iv[i] = is;
    }
  }
}

// Exponents and values of the lobe products, Eq. (4) with Eq. (1).
// FLOPs per sample and lobe: 7 Np (dot, -1, *lambda, +) + 1 (cap) + exp (counted as 1).
template <class T>
void computeLobes(const Unpacked<T>& p, int m, Scratch<T>& s) {
  const T eMax = T(model::kExponentMax);
  for (int j = 0; j < p.J; ++j) {
    T* e = s.e.data() + j * kChunk;
    T* G = s.G.data() + j * kChunk;
#pragma omp simd
    for (int i = 0; i < m; ++i) e[i] = T(0);
    for (int n = 0; n < p.Np; ++n) {
      const T* xh = p.xh.data() + 3 * (j * p.Np + n);
      const T lam = p.lambda[j * p.Np + n];
      const T *px = s.px.data() + n * kChunk, *py = s.py.data() + n * kChunk,
              *pz = s.pz.data() + n * kChunk;
#pragma omp simd
      for (int i = 0; i < m; ++i)
        e[i] += lam * (px[i] * xh[0] + py[i] * xh[1] + pz[i] * xh[2] - T(1));
    }
#pragma omp simd
    for (int i = 0; i < m; ++i) G[i] = expOf(std::min(e[i], eMax));
  }
}

template <class T>
void evaluateTexel(const CpuGradientBackend::Data& d, const ParameterLayout& L,
                   const EvalItem& item, BlockMask mask, Scratch<T>& s) {
  const Unpacked<T> p(L, item.x);
  const int J = L.J, Np = L.Np, K = d.K;
  const bool wantMu = item.g && mask.has(Block::Mu);
  const bool wantXi = item.g && mask.has(Block::Xi);
  const bool wantLambda = item.g && mask.has(Block::Lambda);
  const bool wantAlpha = item.g && mask.has(Block::Alpha);
  const bool wantNonlinear = wantXi || wantLambda || wantAlpha;
  const T eMax = T(model::kExponentMax);

  std::vector<double> gMu(3 * J, 0.0), gLambda(J * Np, 0.0), gS(3 * J * Np, 0.0),
      gAlpha(2 * Np, 0.0);
  double E = 0.0;
  const float* rho[3] = {d.rhoOf(item.texel, 0), d.rhoOf(item.texel, 1), d.rhoOf(item.texel, 2)};

  for (int base = 0; base < K; base += kChunk) {
    const int m = std::min(kChunk, K - base);
    computePsi(d, p, base, m, s);
    computeLobes(p, m, s);

    // rho^ (Eq. 8/11) and residuals: 2 J FLOPs per channel, then 4 per channel.
    T* r = s.r.data();
    T chunkE = T(0);
    for (int c = 0; c < 3; ++c) {
      T* rc = r + c * kChunk;
#pragma omp simd
      for (int i = 0; i < m; ++i) rc[i] = T(0);
      for (int j = 0; j < J; ++j) {
        const T mu = p.mu[3 * j + c];
        const T* G = s.G.data() + j * kChunk;
#pragma omp simd
        for (int i = 0; i < m; ++i) rc[i] += mu * G[i];
      }
      const float* rh = rho[c] + base;
      const float* w = d.w.data() + base;
#pragma omp simd reduction(+ : chunkE)
      for (int i = 0; i < m; ++i) {
        const T diff = rc[i] - rh[i];
        rc[i] = w[i] * diff;
        chunkE += rc[i] * diff;
      }
    }
    E += double(chunkE);
    if (!item.g) continue;

    if (wantAlpha) {
      std::fill(s.qx.begin(), s.qx.end(), T(0));
      std::fill(s.qy.begin(), s.qy.end(), T(0));
      std::fill(s.qz.begin(), s.qz.end(), T(0));
    }
    const T *r0 = r, *r1 = r + kChunk, *r2 = r + 2 * kChunk;
    for (int j = 0; j < J; ++j) {
      const T* G = s.G.data() + j * kChunk;
      const T* e = s.e.data() + j * kChunk;
      if (wantMu) {  // dE/dmu_jc = sum 2 w r_c G_j: 2 FLOPs per sample and channel
        T a0 = 0, a1 = 0, a2 = 0;
#pragma omp simd reduction(+ : a0, a1, a2)
        for (int i = 0; i < m; ++i) {
          a0 += r0[i] * G[i];
          a1 += r1[i] * G[i];
          a2 += r2[i] * G[i];
        }
        gMu[3 * j] += 2.0 * a0;
        gMu[3 * j + 1] += 2.0 * a1;
        gMu[3 * j + 2] += 2.0 * a2;
      }
      if (!wantNonlinear) continue;
      // dE/d(exponent_j) = 2 sum_c w r_c mu_jc G_j, zero where the cap is active: 7 FLOPs.
      const T m0 = T(2) * p.mu[3 * j], m1 = T(2) * p.mu[3 * j + 1], m2 = T(2) * p.mu[3 * j + 2];
      T* RG = s.RG.data();
#pragma omp simd
      for (int i = 0; i < m; ++i)
        RG[i] = e[i] <= eMax ? (r0[i] * m0 + r1[i] * m1 + r2[i] * m2) * G[i] : T(0);
      for (int n = 0; n < Np; ++n) {
        const int jn = j * Np + n;
        const T* xh = p.xh.data() + 3 * jn;
        const T lam = p.lambda[jn];
        const T *px = s.px.data() + n * kChunk, *py = s.py.data() + n * kChunk,
                *pz = s.pz.data() + n * kChunk;
        // Per sample: 6 (dot - 1) + 2 (lambda sum) + 6 (centre sums) = 14 FLOPs.
        T sl = 0, sx = 0, sy = 0, sz = 0;
#pragma omp simd reduction(+ : sl, sx, sy, sz)
        for (int i = 0; i < m; ++i) {
          sl += RG[i] * (px[i] * xh[0] + py[i] * xh[1] + pz[i] * xh[2] - T(1));
          sx += RG[i] * px[i];
          sy += RG[i] * py[i];
          sz += RG[i] * pz[i];
        }
        gLambda[jn] += sl;
        gS[3 * jn] += sx;
        gS[3 * jn + 1] += sy;
        gS[3 * jn + 2] += sz;
        if (wantAlpha) {  // dE/dpsi_n += RG lambda xiHat: 7 FLOPs per sample
          const T cx = lam * xh[0], cy = lam * xh[1], cz = lam * xh[2];
          T *qx = s.qx.data() + n * kChunk, *qy = s.qy.data() + n * kChunk,
            *qz = s.qz.data() + n * kChunk;
#pragma omp simd
          for (int i = 0; i < m; ++i) {
            qx[i] += RG[i] * cx;
            qy[i] += RG[i] * cy;
            qz[i] += RG[i] * cz;
          }
        }
      }
    }
    if (wantAlpha) {
      // dpsi/du = (I - psi psi^T) / s, u = alpha_1 l + alpha_2 v: 23 FLOPs per sample and variate.
      for (int n = 0; n < Np; ++n) {
        const T *px = s.px.data() + n * kChunk, *py = s.py.data() + n * kChunk,
                *pz = s.pz.data() + n * kChunk;
        const T* iv = s.inv.data() + n * kChunk;
        const T *qx = s.qx.data() + n * kChunk, *qy = s.qy.data() + n * kChunk,
                *qz = s.qz.data() + n * kChunk;
        const float *lx = d.lx.data() + base, *ly = d.ly.data() + base, *lz = d.lz.data() + base;
        const float *vx = d.vx.data() + base, *vy = d.vy.data() + base, *vz = d.vz.data() + base;
        T a1 = 0, a2 = 0;
#pragma omp simd reduction(+ : a1, a2)
        for (int i = 0; i < m; ++i) {
          const T qp = qx[i] * px[i] + qy[i] * py[i] + qz[i] * pz[i];
          const T gx = iv[i] * (qx[i] - px[i] * qp), gy = iv[i] * (qy[i] - py[i] * qp),
                  gz = iv[i] * (qz[i] - pz[i] * qp);
          a1 += gx * lx[i] + gy * ly[i] + gz * lz[i];
          a2 += gx * vx[i] + gy * vy[i] + gz * vz[i];
        }
        gAlpha[2 * n] += a1;
        gAlpha[2 * n + 1] += a2;
      }
    }
  }

  *item.f = E;
  if (!item.g) return;
  double* g = item.g;
  if (wantMu)
    for (int i = 0; i < 3 * J; ++i) g[L.muOffset() + i] = gMu[i];
  if (wantLambda)
    for (int i = 0; i < J * Np; ++i) g[L.lambdaOffset() + i] = gLambda[i];
  if (wantXi)
    for (int jn = 0; jn < J * Np; ++jn) {
      // dE/dxi = lambda (I - xiHat xiHat^T) S / |xi|, S = sum RG psi.
      const double* S = &gS[3 * jn];
      const double xh[3] = {p.xh[3 * jn], p.xh[3 * jn + 1], p.xh[3 * jn + 2]};
      const double dot = S[0] * xh[0] + S[1] * xh[1] + S[2] * xh[2];
      const double scale = double(p.lambda[jn]) * double(p.invNorm[jn]);
      for (int a = 0; a < 3; ++a) g[L.xiOffset() + 3 * jn + a] = scale * (S[a] - xh[a] * dot);
    }
  if (wantAlpha)
    for (int i = 0; i < 2 * Np; ++i) g[L.alphaOffset() + i] = gAlpha[i];
}

template <class T>
void muSystemTexel(const CpuGradientBackend::Data& d, const ParameterLayout& L,
                   const MuSystemItem& item, Scratch<T>& s) {
  const Unpacked<T> p(L, item.x);
  const int J = L.J, K = d.K;
  std::vector<double> A(J * J, 0.0), B(J * 3, 0.0);
  const float* rho[3] = {d.rhoOf(item.texel, 0), d.rhoOf(item.texel, 1), d.rhoOf(item.texel, 2)};
  for (int base = 0; base < K; base += kChunk) {
    const int m = std::min(kChunk, K - base);
    computePsi(d, p, base, m, s);
    computeLobes(p, m, s);
    const float* w = d.w.data() + base;
    for (int j = 0; j < J; ++j) {
      const T* Gj = s.G.data() + j * kChunk;
      T* wG = s.RG.data();
#pragma omp simd
      for (int i = 0; i < m; ++i) wG[i] = w[i] * Gj[i];
      for (int jj = j; jj < J; ++jj) {
        const T* Gk = s.G.data() + jj * kChunk;
        T a = 0;
#pragma omp simd reduction(+ : a)
        for (int i = 0; i < m; ++i) a += wG[i] * Gk[i];
        A[j * J + jj] += a;
      }
      for (int c = 0; c < 3; ++c) {
        const float* rh = rho[c] + base;
        T b = 0;
#pragma omp simd reduction(+ : b)
        for (int i = 0; i < m; ++i) b += wG[i] * rh[i];
        B[j * 3 + c] += b;
      }
    }
  }
  for (int j = 0; j < J; ++j)
    for (int jj = 0; jj < J; ++jj) item.A[j * J + jj] = jj >= j ? A[j * J + jj] : A[jj * J + j];
  std::copy(B.begin(), B.end(), item.B);
}

template <class T>
Scratch<T>& scratchFor(const ParameterLayout& L) {
  thread_local Scratch<T> s;
  s.resize(L.J, L.Np);
  return s;
}

}  // namespace

CpuGradientBackend::CpuGradientBackend(Precision precision) : precision_(precision) {}
CpuGradientBackend::~CpuGradientBackend() = default;

std::string CpuGradientBackend::name() const {
  return precision_ == Precision::Float ? "cpu" : "cpu-double";
}

void CpuGradientBackend::bind(const Btf& btf) {
  auto d = std::make_unique<Data>();
  d->K = btf.pairCount();
  const Sampling& S = btf.sampling();
  const int K = d->K;
  for (auto* v : {&d->lx, &d->ly, &d->lz, &d->vx, &d->vy, &d->vz, &d->w}) v->resize(K);
  for (int k = 0; k < K; ++k) {
    const auto& l = S.light(k).w;
    const auto& v = S.view(k).w;
    d->lx[k] = float(l.x());
    d->ly[k] = float(l.y());
    d->lz[k] = float(l.z());
    d->vx[k] = float(v.x());
    d->vy[k] = float(v.y());
    d->vz[k] = float(v.z());
    d->w[k] = S.weight(k);
  }
  d->rho.resize(std::size_t(btf.texelCount()) * 3 * K);
  tbb::parallel_for(0, btf.texelCount(), [&](int t) {
    const float* src = btf.abrdf(t);
    for (int c = 0; c < 3; ++c) {
      float* dst = d->rho.data() + (std::size_t(t) * 3 + c) * K;
      for (int k = 0; k < K; ++k) dst[k] = src[3 * k + c];
    }
  });
  data_ = std::move(d);
}

void CpuGradientBackend::evaluate(const ParameterLayout& L, std::span<const EvalItem> items,
                                  BlockMask mask) {
  tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t i) {
    if (precision_ == Precision::Float)
      evaluateTexel<float>(*data_, L, items[i], mask, scratchFor<float>(L));
    else
      evaluateTexel<double>(*data_, L, items[i], mask, scratchFor<double>(L));
  });
}

void CpuGradientBackend::muSystems(const ParameterLayout& L, std::span<const MuSystemItem> items) {
  tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t i) {
    if (precision_ == Precision::Float)
      muSystemTexel<float>(*data_, L, items[i], scratchFor<float>(L));
    else
      muSystemTexel<double>(*data_, L, items[i], scratchFor<double>(L));
  });
}

double CpuGradientBackend::flopsPerEvaluation(int K, const ParameterLayout& L) {
  // The counts written beside each loop above, per sample:
  const double J = L.J, Np = L.Np;
  const double psi = 17 * Np;
  const double lobes = J * (7 * Np + 2);     // exponent sum, cap, exp
  const double model = 3 * (2 * J) + 3 * 4;  // rho^ and residuals
  const double gradMu = J * 3 * 2;
  const double gradExponent = J * 7;
  const double gradNonlinear = J * Np * (14 + 7);  // lambda, centre sums, dE/dpsi
  const double gradAlpha = Np * 23;
  return K * (psi + lobes + model + gradMu + gradExponent + gradNonlinear + gradAlpha);
}

}  // namespace lobe
