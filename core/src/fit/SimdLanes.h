#pragma once
// SIMD lanes for the CPU gradient kernel (CpuGradientKernel.h): GCC vector extensions as
// wide as one register of the target, in float and in double, with the operations the
// kernel takes from intrinsics. Private to core/src/fit; included, through the kernel,
// only by CpuGradientBackend.cpp, so that everything here has internal linkage there.

#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <immintrin.h>
#endif

#include "lobe/model/FastExp.h"

namespace lobe {
namespace {

// Bytes of one SIMD block: a register of the widest vector extension targeted.
// (Wider GCC vectors than the target's registers compile, but spill badly.)
#if defined(__AVX512F__)
constexpr int kSimdBytes = 64;
#elif defined(__AVX__)
constexpr int kSimdBytes = 32;
#else
constexpr int kSimdBytes = 16;
#endif

// SIMD lanes of the kernel's precision. sqrt, min and max come from intrinsics:
// std::sqrt may set errno, so GCC will not vectorise it without -fno-math-errno,
// and the ?: form of min is a compare and a blend where min is one instruction.
template <class T>
struct Lanes;

template <>
struct Lanes<float> {
  using T = float;
  typedef float V __attribute__((vector_size(kSimdBytes)));
  typedef std::int32_t I __attribute__((vector_size(kSimdBytes)));
  static constexpr int W = kSimdBytes / sizeof(T);
  static constexpr float kExpMin = -87.0f;  // see FastExp.h
  static V load(const float* q) {
    V v;
    std::memcpy(&v, q, sizeof v);
    return v;
  }
  template <int N>
  static void expInRange(V (&x)[N]) {
    model::fastExpInRange<V, I, N>(x);
  }
#if defined(__AVX512F__)
  // 1 / sqrt(x) for x >= kPsiEpsilon^2 = 1e-6: the 14-bit estimate and one Newton
  // step y (3 - x y^2) / 2, relative error 2^-28 before rounding and about 2 ulp
  // after. sqrt and divide share one divider and took 16 % of the value-only pass.
  // (AVX2's estimate has 12 bits: one step would leave 2^-24, not enough.)
  static V rsqrt(V x) {
    const V y = V(_mm512_rsqrt14_ps(__m512(x)));
    return (T(0.5) * y) * (T(3) - x * y * y);
  }
  static V min(V a, V b) {
    return V(_mm512_min_ps(__m512(a), __m512(b)));
  }
  static V max(V a, V b) {
    return V(_mm512_max_ps(__m512(a), __m512(b)));
  }
#elif defined(__AVX__)
  static V rsqrt(V x) {
    return T(1) / V(_mm256_sqrt_ps(__m256(x)));
  }
  static V min(V a, V b) {
    return V(_mm256_min_ps(__m256(a), __m256(b)));
  }
  static V max(V a, V b) {
    return V(_mm256_max_ps(__m256(a), __m256(b)));
  }
#elif defined(__SSE2__)
  static V rsqrt(V x) {
    return T(1) / V(_mm_sqrt_ps(__m128(x)));
  }
  static V min(V a, V b) {
    return V(_mm_min_ps(__m128(a), __m128(b)));
  }
  static V max(V a, V b) {
    return V(_mm_max_ps(__m128(a), __m128(b)));
  }
#else
  static V rsqrt(V x) {
    for (int i = 0; i < W; ++i) x[i] = T(1) / std::sqrt(x[i]);
    return x;
  }
  static V min(V a, V b) {
    return a < b ? a : b;
  }
  static V max(V a, V b) {
    return a > b ? a : b;
  }
#endif
};

template <>
struct Lanes<double> {
  using T = double;
  typedef double V __attribute__((vector_size(kSimdBytes)));
  typedef std::int64_t I __attribute__((vector_size(kSimdBytes)));
  typedef float Half __attribute__((vector_size(kSimdBytes / 2)));  // W floats
  static constexpr int W = kSimdBytes / sizeof(T);
  static constexpr double kExpMin = -708.0;  // see FastExp.h
  static V load(const float* q) {            // the bound data is float for both precisions
    Half h;
    std::memcpy(&h, q, sizeof h);
    return __builtin_convertvector(h, V);
  }
  template <int N>
  static void expInRange(V (&x)[N]) {
    model::fastExp64InRange<V, I, N>(x);
  }
  // 1 / sqrt exactly: for doubles the estimate needs two Newton steps, which
  // measured slower.
#if defined(__AVX512F__)
  static V rsqrt(V x) {
    return T(1) / V(_mm512_sqrt_pd(__m512d(x)));
  }
  static V min(V a, V b) {
    return V(_mm512_min_pd(__m512d(a), __m512d(b)));
  }
  static V max(V a, V b) {
    return V(_mm512_max_pd(__m512d(a), __m512d(b)));
  }
#elif defined(__AVX__)
  static V rsqrt(V x) {
    return T(1) / V(_mm256_sqrt_pd(__m256d(x)));
  }
  static V min(V a, V b) {
    return V(_mm256_min_pd(__m256d(a), __m256d(b)));
  }
  static V max(V a, V b) {
    return V(_mm256_max_pd(__m256d(a), __m256d(b)));
  }
#elif defined(__SSE2__)
  static V rsqrt(V x) {
    return T(1) / V(_mm_sqrt_pd(__m128d(x)));
  }
  static V min(V a, V b) {
    return V(_mm_min_pd(__m128d(a), __m128d(b)));
  }
  static V max(V a, V b) {
    return V(_mm_max_pd(__m128d(a), __m128d(b)));
  }
#else
  static V rsqrt(V x) {
    for (int i = 0; i < W; ++i) x[i] = T(1) / std::sqrt(x[i]);
    return x;
  }
  static V min(V a, V b) {
    return a < b ? a : b;
  }
  static V max(V a, V b) {
    return a > b ? a : b;
  }
#endif
};

template <class T>
using Vec = typename Lanes<T>::V;

using Wide = Vec<double>;

// The lanes of v as double lanes: the two halves of the float lanes, added.
inline Wide widened(const Vec<float>& v) {
  constexpr int H = Lanes<double>::W;
  Wide lo, hi;
  for (int i = 0; i < H; ++i) {
    lo[i] = v[i];
    hi[i] = v[H + i];
  }
  return lo + hi;
}
inline Wide widened(const Wide& v) {
  return v;
}

inline double laneSum(const Wide& v) {
  double s = 0.0;
  for (int i = 0; i < Lanes<double>::W; ++i) s += v[i];
  return s;
}

}  // namespace
}  // namespace lobe
