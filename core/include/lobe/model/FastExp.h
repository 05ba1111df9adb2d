#pragma once
// Branch-free exp for the CPU gradient kernel. Cody-Waite range reduction
// x = n ln2 + r, |r| <= ln2/2, then a polynomial in r and 2^n built in the
// exponent bits. The templates take a scalar or a GCC vector of lanes (the
// comparisons, ?: and bit casts below work lane-wise on both), so the kernel's
// SIMD blocks and the scalar function share one definition.

#include <bit>
#include <cstdint>

namespace lobe::model {

// Float lanes F with int32 lanes I of the same width: the degree-6 minimax
// polynomial of Cephes' expf (relative error about 2 ulp on the range).
// Each x[i] must lie in [-87, 88] (fastExpLanes clamps first). The N arguments
// go step by step together: one exp is a chain of 15 dependent operations, so
// a caller with several independent ones (the kernel's lobes) keeps N chains in
// flight instead of waiting on one.
template <class F, class I, int N>
inline void fastExpInRange(F (&x)[N]) {
  // Round x / ln2 to the nearest integer n by adding 1.5 * 2^23: the sum's
  // mantissa then holds n in its low bits (|n| <= 127, far below 2^22), so the
  // same sum gives n as a float (minus the constant) and as an integer (minus
  // its bits). floorf does not vectorise without SSE4.1, and a float-to-int
  // conversion would cost one more instruction; this is one FMA.
  constexpr float kRound = 12582912.0f;  // 1.5 * 2^23
  F t[N], r[N], p[N];
  for (int i = 0; i < N; ++i) t[i] = x[i] * 1.44269504088896341f + kRound;
  for (int i = 0; i < N; ++i) {
    const F n = t[i] - kRound;
    r[i] = x[i] - n * 0.693359375f;     // ln2 split in a high part exact in float ...
    r[i] = r[i] - n * -2.12194440e-4f;  // ... and the low remainder
  }
  for (int i = 0; i < N; ++i) p[i] = r[i] * 1.9875691500e-4f + 1.3981999507e-3f;
  for (int i = 0; i < N; ++i) p[i] = p[i] * r[i] + 8.3334519073e-3f;
  for (int i = 0; i < N; ++i) p[i] = p[i] * r[i] + 4.1665795894e-2f;
  for (int i = 0; i < N; ++i) p[i] = p[i] * r[i] + 1.6666665459e-1f;
  for (int i = 0; i < N; ++i) p[i] = p[i] * r[i] + 5.0000001201e-1f;
  for (int i = 0; i < N; ++i) p[i] = p[i] * r[i] * r[i] + r[i] + 1.0f;
  for (int i = 0; i < N; ++i) {
    // 2^n: (n + 127) << 23, with n = bits(t) - bits(kRound).
    const I twoN = (std::bit_cast<I>(t[i]) - (std::bit_cast<std::int32_t>(kRound) - 127)) << 23;
    x[i] = p[i] * std::bit_cast<F>(twoN);
  }
}

template <class F, class I>
inline F fastExpLanes(F x) {
  // Inputs below -87 would make a denormal or zero; exp(-87) = 1.6e-38 is
  // already below anything a lobe contributes, so clamp instead of branching.
  x = x < -87.0f ? -87.0f : x;
  x = x > 88.0f ? 88.0f : x;
  F a[1] = {x};
  fastExpInRange<F, I, 1>(a);
  return a[0];
}

// Double lanes D with int64 lanes L: the same reduction with Cephes' split of
// ln2 for double and the Taylor series to degree 13, whose truncation error
// (ln2/2)^14 / 14! = 4e-18 is below double rounding. Each x[i] must lie in
// [-708, 709] (exp(-708) = 3e-308 is the last normal double; above 709, 2^n
// overflows).
template <class D, class L, int N>
inline void fastExp64InRange(D (&x)[N]) {
  constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52, as above
  D t[N], r[N], p[N];
  for (int i = 0; i < N; ++i) t[i] = x[i] * 1.4426950408889634074 + kRound;
  for (int i = 0; i < N; ++i) {
    const D n = t[i] - kRound;
    r[i] = x[i] - n * 6.93145751953125e-1;
    r[i] = r[i] - n * 1.42860682030941723212e-6;
  }
  constexpr double kInverseFactorial[] = {
      1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0,
      1.0 / 362880.0,     1.0 / 40320.0,     1.0 / 5040.0,     1.0 / 720.0,
      1.0 / 120.0,        1.0 / 24.0,        1.0 / 6.0,        0.5};  // 1/13! .. 1/2!
  for (int i = 0; i < N; ++i) p[i] = r[i] * kInverseFactorial[0] + kInverseFactorial[1];
  for (int k = 2; k < 12; ++k)
    for (int i = 0; i < N; ++i) p[i] = p[i] * r[i] + kInverseFactorial[k];
  for (int i = 0; i < N; ++i) p[i] = p[i] * r[i] * r[i] + r[i] + 1.0;
  for (int i = 0; i < N; ++i) {
    const L twoN = (std::bit_cast<L>(t[i]) - (std::bit_cast<std::int64_t>(kRound) - 1023)) << 52;
    x[i] = p[i] * std::bit_cast<D>(twoN);
  }
}

inline float fastExp(float x) {
  return fastExpLanes<float, std::int32_t>(x);
}

}  // namespace lobe::model
