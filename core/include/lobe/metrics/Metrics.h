#pragma once
// Error and size metrics for comparing an approximation with a measured BTF
// (docs/MODEL.md, "Metrics"): SE ratio, PSNR, compression ratio, per-texel errors.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "lobe/btf/Btf.h"

namespace lobe::metrics {

// Running sums for SE ratio = sum ||rho - rho^||^2 / sum ||rho||^2 (docs/MODEL.md "Metrics"), in
// double so that 10^9 float samples still sum without visible loss.
struct ErrorSums {
  double squaredError = 0;
  double squaredReference = 0;
  double peak = 0;         // max |reference|, the PSNR peak
  std::int64_t count = 0;  // number of scalar samples (texels x pairs x channels)

  void add(float reference, float approximation) {
    const double r = reference;
    const double d = r - double(approximation);
    squaredError += d * d;
    squaredReference += r * r;
    peak = std::max(peak, std::fabs(r));
    ++count;
  }
  void merge(const ErrorSums& o);
};

// The PSNR reported for an exact reconstruction (MSE == 0). JSON has no +inf, so we cap: 200 dB
// is beyond any float-vs-float difference (a 1-ulp float error on every sample is ~140 dB).
inline constexpr double kPsnrCapDb = 200.0;

// 100 * squaredError / squaredReference. Black reference (docs/MODEL.md: must not divide by zero):
// 0 if the approximation is black too, else 100 (the error is all there is).
double seRatioPercent(const ErrorSums& sums);

// 10 log10(peak^2 / MSE), peak = max |reference|. Capped at kPsnrCapDb (also when MSE == 0);
// 0 when the reference is black (no signal to speak of) or empty.
double psnrDb(const ErrorSums& sums);

// raw / stored; 0 when stored is 0 (undefined, and JSON must stay finite).
double compressionRatio(std::size_t rawBytes, std::size_t storedBytes);

// Parameters per texel of the SRBF model (docs/MODEL.md, Eq. (8)/(11)): 3J colours + 2*J*Np centre
// degrees of freedom + J*Np bandwidths + 2*Np alphas. J = 8, Np = 3 -> 102.
std::size_t parameterCountPerTexel(int J, int Np);
// Bytes of all texels' parameters stored as half floats, as in the paper (2 bytes per number).
std::size_t parameterBytes(int texels, int J, int Np);

// Error sums over all texels, pairs and channels. Throws lobe::InputError when the two BTFs
// differ in texel or pair count. Deterministic (fixed reduction order).
ErrorSums compare(const lobe::Btf& reference, const lobe::Btf& approximation);

// SE ratio (percent) of each texel's ABRDF, for error maps; same shape rules as compare().
std::vector<double> perTexelSeRatioPercent(const lobe::Btf& reference,
                                           const lobe::Btf& approximation);

}  // namespace lobe::metrics
