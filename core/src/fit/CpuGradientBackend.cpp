#include "lobe/fit/CpuGradientBackend.h"

#include <tbb/parallel_for.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "CpuGaussNewtonKernel.h"
#include "CpuGradientKernel.h"
#include "lobe/btf/Btf.h"

namespace lobe {

namespace {

template <class S>
S& scratchFor(const ParameterLayout& L) {
  thread_local S s;
  s.resize(L.J, L.Np);
  return s;
}

// Flushes denormal inputs and results to zero while a thread runs the kernel, then
// restores its MXCSR. A lobe far from a sample has G = exp(-87) = 1.6e-38 (the
// fastExp floor; the smallest normal float is 1.2e-38), so its products with
// residuals, mu and psi are denormal, and every SIMD operation on a denormal takes a
// microcode assist of about 100 cycles: without this the float kernel takes 4x as
// long (the previous one 1.9x). Those terms are 30 orders of magnitude below the
// sums they enter, so zero is as good; the TexelFitter fits come out the same to
// the last digit. (Double denormals start at 2.2e-308, far below this kernel.)
class DenormalsAreZero {
 public:
#if defined(__SSE2__)
  DenormalsAreZero() : saved_(_mm_getcsr()) {
    _mm_setcsr(saved_ | kFtz | kDaz);
  }
  ~DenormalsAreZero() {
    _mm_setcsr(saved_);
  }
  DenormalsAreZero(const DenormalsAreZero&) = delete;
  DenormalsAreZero& operator=(const DenormalsAreZero&) = delete;

 private:
  static constexpr unsigned kFtz = 0x8000, kDaz = 0x0040;  // MXCSR bits 15 and 6
  unsigned saved_;
#endif
};

// Calls f(std::integral_constant<int, Np>{}): with Np a constant, the variate loops
// unroll and psi stays in registers.
template <class F>
void withVariates(int Np, F&& f) {
  static_assert(kMaxVariates == 8, "withVariates covers 1..kMaxVariates");
  switch (Np) {
    case 1:
      return f(std::integral_constant<int, 1>{});
    case 2:
      return f(std::integral_constant<int, 2>{});
    case 3:
      return f(std::integral_constant<int, 3>{});
    case 4:
      return f(std::integral_constant<int, 4>{});
    case 5:
      return f(std::integral_constant<int, 5>{});
    case 6:
      return f(std::integral_constant<int, 6>{});
    case 7:
      return f(std::integral_constant<int, 7>{});
    case 8:
      return f(std::integral_constant<int, 8>{});
  }
}

void checkLayout(const ParameterLayout& L) {
  if (L.J < 1 || L.Np < 1 || L.Np > kMaxVariates)
    throw std::invalid_argument("CpuGradientBackend: layout with J = " + std::to_string(L.J) +
                                ", Np = " + std::to_string(L.Np) +
                                "; J must be at least 1 and Np in 1.." +
                                std::to_string(kMaxVariates));
}

}  // namespace

CpuGradientBackend::CpuGradientBackend(Precision precision) : precision_(precision) {}
CpuGradientBackend::~CpuGradientBackend() = default;

std::string CpuGradientBackend::name() const {
  return precision_ == Precision::Float ? "cpu" : "cpu-double";
}

void CpuGradientBackend::bind(const Btf& btf) {
  // The data of the previous bind is overwritten in place: a hierarchy binds a
  // band of up to 8192 texels (0.65 GB at 81 x 81 pairs) for every pass and
  // upsampling, and a fresh allocation each time cost its zero fill and page
  // faults (about a tenth of a 64^2 fit's profile) and briefly held two bands.
  if (!data_) data_ = std::make_unique<Data>();
  if (subsample_) subsample_->stride = 0;  // formed again on the next use
  Data& d = *data_;
  d.K = btf.pairCount();
  d.Kp = (d.K + kBlock - 1) / kBlock * kBlock;
  const Sampling& S = btf.sampling();
  const int K = d.K, Kp = d.Kp;
  // Padding pairs: l = v = z (any unit vectors would do) with weight 0.
  for (auto* v : {&d.lx, &d.ly, &d.vx, &d.vy, &d.w}) v->assign(Kp, 0.0f);
  for (auto* v : {&d.lz, &d.vz}) v->assign(Kp, 1.0f);
  for (int k = 0; k < K; ++k) {
    const auto& l = S.light(k).w;
    const auto& v = S.view(k).w;
    d.lx[k] = float(l.x());
    d.ly[k] = float(l.y());
    d.lz[k] = float(l.z());
    d.vx[k] = float(v.x());
    d.vy[k] = float(v.y());
    d.vz[k] = float(v.z());
    d.w[k] = S.weight(k);
  }
  // Every element is written below, the padding included, so the old contents
  // need no clearing.
  d.rho.resize(std::size_t(btf.texelCount()) * 3 * Kp);
  tbb::parallel_for(0, btf.texelCount(), [&](int t) {
    const float* src = btf.abrdf(t);
    for (int c = 0; c < 3; ++c) {
      float* dst = d.rho.data() + (std::size_t(t) * 3 + c) * Kp;
      for (int k = 0; k < K; ++k) dst[k] = src[3 * k + c];
      std::fill(dst + K, dst + Kp, 0.0f);
    }
  });
}

void CpuGradientBackend::evaluate(const ParameterLayout& L, std::span<const EvalItem> items,
                                  BlockMask mask) {
  checkLayout(L);
  withVariates(L.Np, [&](auto np) {
    constexpr int NP = decltype(np)::value;
    tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t i) {
      const DenormalsAreZero daz;
      if (precision_ == Precision::Float)
        evaluateTexel<float, NP>(*data_, L, items[i], mask, scratchFor<Scratch<float>>(L));
      else
        evaluateTexel<double, NP>(*data_, L, items[i], mask, scratchFor<Scratch<double>>(L));
    });
  });
}

void CpuGradientBackend::muSystems(const ParameterLayout& L, std::span<const MuSystemItem> items) {
  checkLayout(L);
  withVariates(L.Np, [&](auto np) {
    constexpr int NP = decltype(np)::value;
    tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t i) {
      const DenormalsAreZero daz;
      if (precision_ == Precision::Float)
        muSystemTexel<float, NP>(*data_, L, items[i], scratchFor<Scratch<float>>(L));
      else
        muSystemTexel<double, NP>(*data_, L, items[i], scratchFor<Scratch<double>>(L));
    });
  });
}

bool CpuGradientBackend::gaussNewtonMatrices(const ParameterLayout& L,
                                             std::span<const GaussNewtonItem> items,
                                             std::span<const int> free, int stride) {
  checkLayout(L);
  if (!subsample_) subsample_ = std::make_unique<Subsample>();
  formSubsample(*data_, std::max(1, stride), *subsample_);
  withVariates(L.Np, [&](auto np) {
    constexpr int NP = decltype(np)::value;
    tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t i) {
      const DenormalsAreZero daz;
      if (precision_ == Precision::Float)
        gaussNewtonTexel<float, NP>(*subsample_, L, items[i], free,
                                    scratchFor<GnScratch<float>>(L));
      else
        gaussNewtonTexel<double, NP>(*subsample_, L, items[i], free,
                                     scratchFor<GnScratch<double>>(L));
    });
  });
  return true;
}

double CpuGradientBackend::flopsPerEvaluation(int K, const ParameterLayout& L) {
  // The counts written beside each step of the kernel (CpuGradientKernel.h), per measured
  // sample (the zero-weight padding to whole blocks is not counted).
  const double J = L.J, Np = L.Np;
  const double psi = 20 * Np;
  const double lobes = J * (8 * Np - 1 + 1 + 1);  // exponent, cap, exp
  const double model = J * 6 + 3 * 4;             // rho^ and residuals
  const double gradMu = J * 6;
  const double gradExponent = J * 6;
  const double gradNonlinear = J * Np * (14 + 6);  // lambda and centre sums, dE/dpsi
  const double gradAlpha = Np * 26;
  return K * (psi + lobes + model + gradMu + gradExponent + gradNonlinear + gradAlpha);
}

}  // namespace lobe
