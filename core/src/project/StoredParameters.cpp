#include "lobe/project/StoredParameters.h"

#include <Imath/half.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "lobe/btf/TexelStore.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/model/CoefficientSolve.h"
#include "lobe/project/Project.h"

namespace lobe {

using Eigen::MatrixXd;

namespace {

// The neighbouring half value of the half-exact v, towards +infinity (direction 1)
// or -infinity (-1); v itself at the end of the finite range.
double halfStep(double v, int direction) {
  const Imath::half h = Imath::half(static_cast<float>(v));
  bool negative = (h.bits() & 0x8000) != 0;
  unsigned magnitude = h.bits() & 0x7fffu;
  if ((direction > 0) != negative) {
    if (magnitude >= 0x7bffu) return v;  // the largest finite half
    ++magnitude;
  } else if (magnitude == 0) {
    negative = !negative;  // through zero to the smallest subnormal
    magnitude = 1;
  } else {
    --magnitude;
  }
  Imath::half r;
  r.setBits((unsigned short)((negative ? 0x8000u : 0u) | magnitude));
  return double(float(r));
}

}  // namespace

MatrixXd sequentialHalfCoefficients(const MatrixXd& A, const MatrixXd& B, double lower,
                                    double upper) {
  const int J = int(A.rows());
  // A ridge of 1e-12 of the mean diagonal, as the fit's exact mu block (TexelFitter).
  MatrixXd mu = model::solveCoefficients(A, B, 1e-12, lower, upper);
  std::vector<int> order(static_cast<std::size_t>(J));
  std::iota(order.begin(), order.end(), 0);
  // The lobes that carry the most of rho^ first: their rounding is the one the
  // others can best make up for.
  std::vector<double> weight(static_cast<std::size_t>(J));
  for (int j = 0; j < J; ++j) weight[std::size_t(j)] = mu.row(j).norm() * std::sqrt(A(j, j));
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return weight[std::size_t(a)] > weight[std::size_t(b)]; });
  for (int step = 0; step < J; ++step) {
    const int j = order[std::size_t(step)];
    for (int c = 0; c < mu.cols(); ++c) mu(j, c) = roundToHalf(mu(j, c));
    const std::vector<int> fixed(order.begin(), order.begin() + step + 1);
    const std::vector<int> rest(order.begin() + step + 1, order.end());
    if (rest.empty()) break;
    // A_RR mu_R = B_R - A_RF mu_F: the normal equations with the rounded lobes fixed.
    const MatrixXd Arr = A(rest, rest);
    const MatrixXd Br = B(rest, Eigen::all) - A(rest, fixed) * mu(fixed, Eigen::all);
    mu(rest, Eigen::all) = model::solveCoefficients(Arr, Br, 1e-12, lower, upper);
  }
  // Then single steps to the neighbouring half value of one coefficient while one
  // lowers sum_c mu_c^T A mu_c - 2 B_c . mu_c (a local minimum on the half grid):
  // changing mu_jc by d changes it by d^2 A_jj + 2 d (A mu_c - B_c)_j.
  for (int sweep = 0; sweep < 4; ++sweep) {
    bool moved = false;
    for (int c = 0; c < mu.cols(); ++c) {
      Eigen::VectorXd r = A * mu.col(c) - B.col(c);
      for (int j = 0; j < J; ++j) {
        for (const int direction : {1, -1}) {
          const double next = halfStep(mu(j, c), direction);
          if (next < lower || next > upper) continue;
          const double d = next - mu(j, c);
          if (d == 0.0 || !(d * d * A(j, j) + 2.0 * d * r[j] < 0.0)) continue;
          mu(j, c) = next;
          r += d * A.col(j);
          moved = true;
          break;
        }
      }
    }
    if (!moved) break;
  }
  return mu;
}

StoredParameters storeAsHalf(const TexelStore& store, const FitSettings& settings,
                             const std::vector<double>& params, GradientBackend& backend,
                             double inputMax, std::size_t bandTexels) {
  const ParameterLayout L = settings.layout();
  const int n = L.size(), J = L.J;
  const int W = store.width(), H = store.height();
  const int rows = int(std::clamp<std::size_t>(bandTexels / std::size_t(W), 1, std::size_t(H)));
  const double bMax = settings.muBoundScale * inputMax;
  // Within half's finite range: an HDR input's bound can pass it.
  const double upper = std::min(bMax, kHalfMax);
  const double lower = std::max(settings.muLower(bMax), -kHalfMax);

  StoredParameters out;
  out.params = quantiseToHalf(L, params);
  // Rounding must not leave the fit's bounds (section 7.2; an editable fit's
  // bandwidth floor of 0.1 rounds to 0.09998): such a number takes the
  // neighbouring half value inside.
  const auto inside = [](double& v, double lo, double hi) {
    if (v < lo) v = halfStep(v, 1);
    if (v > hi) v = halfStep(v, -1);
  };
  for (std::size_t o = 0; o < out.params.size(); o += std::size_t(n)) {
    double* x = out.params.data() + o;
    for (int j = 0; j < J; ++j)
      for (int v = 0; v < L.Np; ++v)
        inside(x[L.lambda(j, v)], settings.lambdaLower(), settings.lambdaMax);
    for (int i = L.alphaOffset(); i < L.size(); ++i)
      inside(x[i], -settings.alphaBound, settings.alphaBound);
  }
  out.errors.assign(std::size_t(store.texelCount()), 0.0);
  out.sums.peak = inputMax;
  out.sums.count = std::int64_t(store.texelCount()) * store.pairCount() * 3;
  for (int y0 = 0; y0 < H; y0 += rows) {
    const int y1 = std::min(H, y0 + rows);
    const Btf band = store.load(0, y0, W, y1 - y0);
    TexelFitter fitter(backend, band, settings);  // binds the band
    const int T = band.texelCount();
    std::vector<int> texels(static_cast<std::size_t>(T));
    std::iota(texels.begin(), texels.end(), 0);
    const std::size_t first = std::size_t(y0) * W;
    const std::vector<double> plain(out.params.begin() + std::ptrdiff_t(first * n),
                                    out.params.begin() + std::ptrdiff_t((first + T) * n));
    // The mu normal equations at the rounded lobes, from the backend's kernel.
    std::vector<double> A(std::size_t(T) * J * J), B(std::size_t(T) * J * 3);
    std::vector<MuSystemItem> systems(static_cast<std::size_t>(T));
    for (int t = 0; t < T; ++t)
      systems[std::size_t(t)] = {t, plain.data() + std::size_t(t) * n,
                                 A.data() + std::size_t(t) * J * J,
                                 B.data() + std::size_t(t) * J * 3};
    backend.muSystems(L, systems);
    std::vector<double> resolved = plain;
    tbb::parallel_for(0, T, [&](int t) {
      using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
      const MatrixXd a = Eigen::Map<const RowMajor>(A.data() + std::size_t(t) * J * J, J, J);
      const MatrixXd b = Eigen::Map<const RowMajor>(B.data() + std::size_t(t) * J * 3, J, 3);
      const MatrixXd mu = sequentialHalfCoefficients(a, b, lower, upper);
      double* x = resolved.data() + std::size_t(t) * n;
      for (int j = 0; j < J; ++j)
        for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = mu(j, c);
    });
    // Each texel keeps whichever of the two has the lower E_err.
    const std::vector<double> ePlain = fitter.errors(texels, plain);
    const std::vector<double> eResolved = fitter.errors(texels, resolved);
    for (int t = 0; t < T; ++t) {
      const bool better = eResolved[std::size_t(t)] < ePlain[std::size_t(t)] ||
                          !std::isfinite(ePlain[std::size_t(t)]);
      const std::vector<double>& from = better ? resolved : plain;
      std::copy(from.begin() + std::ptrdiff_t(std::size_t(t) * n),
                from.begin() + std::ptrdiff_t(std::size_t(t + 1) * n),
                out.params.begin() + std::ptrdiff_t((first + std::size_t(t)) * n));
      const double e = better ? eResolved[std::size_t(t)] : ePlain[std::size_t(t)];
      out.errors[first + std::size_t(t)] = e;
      out.sums.squaredError += e;
      out.sums.squaredReference += fitter.norm2()[std::size_t(t)];
      out.resolved += better;
    }
  }
  return out;
}

}  // namespace lobe
