#pragma once
// A branch-free float exp that GCC and Clang auto-vectorise inside sample loops.
// Cody-Waite range reduction x = n ln2 + r, |r| <= ln2/2, and the degree-6
// minimax polynomial of Cephes' expf (relative error about 2 ulp on the range).

#include <bit>
#include <cstdint>

namespace lobe::model {

inline float fastExp(float x) {
  // Inputs below -87 would make a denormal or zero; exp(-87) = 1.6e-38 is
  // already below anything a lobe contributes, so clamp instead of branching.
  x = x < -87.0f ? -87.0f : x;
  x = x > 88.0f ? 88.0f : x;
  const float n = __builtin_floorf(x * 1.44269504088896341f + 0.5f);
  float r = x - n * 0.693359375f;  // ln2 split in a high part exact in float ...
  r = r - n * -2.12194440e-4f;     // ... and the low remainder
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  const std::int32_t bits = (std::int32_t(n) + 127) << 23;  // 2^n
  return p * std::bit_cast<float>(bits);
}

}  // namespace lobe::model
