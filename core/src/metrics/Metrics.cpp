#include "lobe/metrics/Metrics.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

#include "lobe/util/Error.h"

namespace lobe::metrics {
namespace {

void requireSameShape(const lobe::Btf& reference, const lobe::Btf& approximation) {
  if (reference.texelCount() != approximation.texelCount() ||
      reference.pairCount() != approximation.pairCount()) {
    throw lobe::InputError("cannot compare '" + approximation.name + "' with '" + reference.name +
                           "': " + std::to_string(approximation.texelCount()) + " texels x " +
                           std::to_string(approximation.pairCount()) + " pairs against " +
                           std::to_string(reference.texelCount()) + " texels x " +
                           std::to_string(reference.pairCount()) + " pairs");
  }
}

ErrorSums texelSums(const lobe::Btf& reference, const lobe::Btf& approximation, int t) {
  const float* rho = reference.abrdf(t);
  const float* rhoHat = approximation.abrdf(t);
  ErrorSums sums;
  for (std::size_t i = 0, n = reference.stride(); i < n; ++i) sums.add(rho[i], rhoHat[i]);
  return sums;
}

}  // namespace

void ErrorSums::merge(const ErrorSums& o) {
  squaredError += o.squaredError;
  squaredReference += o.squaredReference;
  peak = std::max(peak, o.peak);
  count += o.count;
}

double seRatioPercent(const ErrorSums& sums) {
  if (sums.squaredReference == 0.0) return sums.squaredError == 0.0 ? 0.0 : 100.0;
  return 100.0 * sums.squaredError / sums.squaredReference;
}

double psnrDb(const ErrorSums& sums) {
  if (sums.peak == 0.0 || sums.count == 0) return 0.0;
  const double mse = sums.squaredError / double(sums.count);
  if (mse == 0.0) return kPsnrCapDb;
  return std::min(kPsnrCapDb, 10.0 * std::log10(sums.peak * sums.peak / mse));
}

double compressionRatio(std::size_t rawBytes, std::size_t storedBytes) {
  if (storedBytes == 0) return 0.0;
  return double(rawBytes) / double(storedBytes);
}

std::size_t parameterCountPerTexel(int J, int Np) {
  assert(J >= 0 && Np >= 0);
  const std::size_t j = std::size_t(J), np = std::size_t(Np);
  return 3 * j + 2 * j * np + j * np + 2 * np;
}

std::size_t parameterBytes(int texels, int J, int Np) {
  assert(texels >= 0);
  return 2 * std::size_t(texels) * parameterCountPerTexel(J, Np);
}

ErrorSums compare(const lobe::Btf& reference, const lobe::Btf& approximation) {
  requireSameShape(reference, approximation);
  // Deterministic reduce with a fixed grain: the same BTFs give bit-identical sums on any
  // thread count, so reported metrics are reproducible.
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<int>(0, reference.texelCount(), 64), ErrorSums{},
      [&](const tbb::blocked_range<int>& r, ErrorSums sums) {
        for (int t = r.begin(); t != r.end(); ++t)
          sums.merge(texelSums(reference, approximation, t));
        return sums;
      },
      [](ErrorSums a, const ErrorSums& b) {
        a.merge(b);
        return a;
      });
}

std::vector<double> perTexelSeRatioPercent(const lobe::Btf& reference,
                                           const lobe::Btf& approximation) {
  requireSameShape(reference, approximation);
  std::vector<double> ratios(std::size_t(reference.texelCount()));
  tbb::parallel_for(
      tbb::blocked_range<int>(0, reference.texelCount()), [&](const tbb::blocked_range<int>& r) {
        for (int t = r.begin(); t != r.end(); ++t)
          ratios[std::size_t(t)] = seRatioPercent(texelSums(reference, approximation, t));
      });
  return ratios;
}

}  // namespace lobe::metrics
