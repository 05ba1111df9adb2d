#include "lobe/fit/Upsampling.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <stdexcept>

#include "lobe/model/ModelConstants.h"

namespace lobe {

namespace {

struct WindowBounds {
  int px, py;  // the parent (x/2, y/2)
  int x0, x1, y0, y1;
};

WindowBounds windowBounds(int x, int y, int parentWidth, int parentHeight, int radius) {
  assert(x >= 0 && y >= 0 && parentWidth > 0 && parentHeight > 0 && radius >= 0);
  WindowBounds b;
  // Clamped so that an odd child level (whose last column has no own parent
  // when the pyramid rounds down) uses the last parent column.
  b.px = std::min(x / 2, parentWidth - 1);
  b.py = std::min(y / 2, parentHeight - 1);
  b.x0 = std::max(b.px - radius, 0);
  b.x1 = std::min(b.px + radius, parentWidth - 1);
  b.y0 = std::max(b.py - radius, 0);
  b.y1 = std::min(b.py + radius, parentHeight - 1);
  return b;
}

}  // namespace

std::vector<int> parentWindow(int x, int y, int parentWidth, int parentHeight, int radius) {
  const WindowBounds b = windowBounds(x, y, parentWidth, parentHeight, radius);
  std::vector<int> parents;
  parents.reserve(std::size_t((b.x1 - b.x0 + 1) * (b.y1 - b.y0 + 1)));
  for (int py = b.y0; py <= b.y1; ++py)
    for (int px = b.x0; px <= b.x1; ++px) parents.push_back(py * parentWidth + px);
  return parents;
}

int parentWindowCentre(int x, int y, int parentWidth, int parentHeight, int radius) {
  const WindowBounds b = windowBounds(x, y, parentWidth, parentHeight, radius);
  return (b.py - b.y0) * (b.x1 - b.x0 + 1) + (b.px - b.x0);
}

std::vector<double> upsamplingWeights(const float* child,
                                      const std::vector<const float*>& parentData,
                                      const std::vector<float>& pairWeights, int centre) {
  // Without weights K is unknown, and K = 0 would silently fall back to
  // copying the central parent: a caller's mistake, not bad input.
  if (pairWeights.empty())
    throw std::invalid_argument(
        "upsamplingWeights: pass the pair count when the weights are uniform");
  return upsamplingWeights(child, parentData, int(pairWeights.size()), pairWeights, centre);
}

namespace {

// gram(p, q) += sum_i a_p[i] a_q[i] for q <= p (the lower triangle), over the
// n-long columns a_p = cols + p * stride. Four dot products share each pass
// over a_p: four independent accumulators hide the FMA latency that one
// reduction chain is bound by, and a_p is read a quarter as often. Measured
// about 2x faster than Eigen's rankUpdate for this tall, narrow shape
// (K = 6561, P = 9).
void addGramLower(const double* cols, int stride, int n, int columns, Eigen::MatrixXd& gram) {
  for (int p = 0; p < columns; ++p) {
    const double* a = cols + std::size_t(p) * std::size_t(stride);
    for (int q0 = 0; q0 <= p; q0 += 4) {
      const int nq = std::min(4, p + 1 - q0);
      // Short groups repeat column q0; the extra sums are discarded.
      const double* b0 = cols + std::size_t(q0) * std::size_t(stride);
      const double* b1 = cols + std::size_t(q0 + (nq > 1 ? 1 : 0)) * std::size_t(stride);
      const double* b2 = cols + std::size_t(q0 + (nq > 2 ? 2 : 0)) * std::size_t(stride);
      const double* b3 = cols + std::size_t(q0 + (nq > 3 ? 3 : 0)) * std::size_t(stride);
      double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
#pragma omp simd reduction(+ : s0, s1, s2, s3)
      for (int i = 0; i < n; ++i) {
        const double ai = a[i];
        s0 += ai * b0[i];
        s1 += ai * b1[i];
        s2 += ai * b2[i];
        s3 += ai * b3[i];
      }
      const double s[4] = {s0, s1, s2, s3};
      for (int t = 0; t < nq; ++t) gram(p, q0 + t) += s[t];
    }
  }
}

}  // namespace

// Eq. (13) as weighted linear least squares over all K pairs x 3 channels.
// The rows sqrt(w_k) [B_{i-1}(t'_1) ... B_{i-1}(t'_P) | B_i(t)] are assembled a
// chunk at a time (in double, so the Gram sums keep the data's precision) and
// folded into the (P+1)^2 Gram matrix; its last row is then the right-hand
// side G^T W rho and its corner the child's ||rho||^2_w.
std::vector<double> upsamplingWeights(const float* child,
                                      const std::vector<const float*>& parentData, int pairCount,
                                      const std::vector<float>& pairWeights, int centre) {
  const int P = int(parentData.size()), K = pairCount;
  assert(P == 0 || (centre >= 0 && centre < P));
  assert(pairWeights.empty() || int(pairWeights.size()) == K);
  std::vector<double> fallback(std::size_t(P), 0.0);
  if (P == 0) return fallback;
  fallback[std::size_t(centre)] = 1.0;
  if (K <= 0) return fallback;

  // 192 rows x (P+1) doubles, 15 KiB for P = 9: a chunk stays in L1 while its
  // columns are read (P+1)/4 times each.
  constexpr int kPairs = 64, kRows = 3 * kPairs;
  std::vector<double> chunk(std::size_t(kRows) * std::size_t(P + 1));
  Eigen::MatrixXd gram = Eigen::MatrixXd::Zero(P + 1, P + 1);
  std::array<double, kRows> rowScale;  // sqrt(w_k), repeated for the 3 channels
  for (int k0 = 0; k0 < K; k0 += kPairs) {
    const int m = std::min(kPairs, K - k0), n = 3 * m;
    if (!pairWeights.empty())
      for (int k = 0; k < m; ++k) {
        // Quadrature weights are >= 0; a negative one would make the Gram
        // matrix indefinite, so it counts as 0.
        const double s = std::sqrt(std::max(0.0, double(pairWeights[std::size_t(k0 + k)])));
        for (int c = 0; c < 3; ++c) rowScale[std::size_t(3 * k + c)] = s;
      }
    for (int p = 0; p <= P; ++p) {
      const float* src = (p < P ? parentData[std::size_t(p)] : child) + 3 * std::size_t(k0);
      double* dst = chunk.data() + std::size_t(p) * kRows;
      if (pairWeights.empty())
        for (int r = 0; r < n; ++r) dst[r] = double(src[r]);
      else
        for (int r = 0; r < n; ++r) dst[r] = rowScale[std::size_t(r)] * double(src[r]);
    }
    addGramLower(chunk.data(), kRows, n, P + 1, gram);
  }

  const double childNorm2 = gram(P, P);
  if (!(childNorm2 > 0.0) || !gram.allFinite()) return fallback;  // black or non-finite child
  Eigen::MatrixXd G = gram.topLeftCorner(P, P);
  const Eigen::VectorXd b = gram.row(P).head(P).transpose();
  const double meanDiagonal = G.diagonal().mean();
  if (!(meanDiagonal > 0.0)) return fallback;  // every parent black
  // Neighbouring parents in flat regions are nearly collinear; 1e-9 of the mean
  // diagonal (far below float data's own 1e-7 relative noise) makes G positive
  // definite and picks the small-norm blend among the equivalent ones.
  G.diagonal().array() += 1e-9 * meanDiagonal;
  const Eigen::LDLT<Eigen::MatrixXd, Eigen::Lower> ldlt(G);
  if (ldlt.info() != Eigen::Success) return fallback;
  const Eigen::VectorXd w = ldlt.solve(b);
  if (!w.allFinite()) return fallback;
  return std::vector<double>(w.data(), w.data() + P);
}

// Eq. (14).
void blendParameters(const ParameterLayout& layout, const std::vector<const double*>& parentParams,
                     const std::vector<double>& weights, const double* lower, const double* upper,
                     double* out) {
  assert(parentParams.size() == weights.size() && !weights.empty());
  const int size = layout.size(), P = int(weights.size());
  int dominant = 0;  // the parent whose centre replaces a collapsed blend
  for (int p = 1; p < P; ++p)
    if (std::abs(weights[std::size_t(p)]) > std::abs(weights[std::size_t(dominant)])) dominant = p;

  for (int i = 0; i < size; ++i) out[i] = 0.0;
  for (int p = 0; p < P; ++p) {
    const double w = weights[std::size_t(p)];
    const double* params = parentParams[std::size_t(p)];
    for (int i = 0; i < size; ++i) out[i] += w * params[i];
  }

  // Opposite centres can cancel; below the model's own normalisation floor
  // the direction is noise, so the dominant parent's centre stands in.
  for (int j = 0; j < layout.J; ++j)
    for (int n = 0; n < layout.Np; ++n) {
      double* xi = out + layout.xi(j, n);
      double norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
      if (!(norm > model::kCentreNormMin)) {
        const double* d = parentParams[std::size_t(dominant)] + layout.xi(j, n);
        for (int a = 0; a < 3; ++a) xi[a] = d[a];
        norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
        if (!(norm > model::kCentreNormMin)) {  // that parent's centre is degenerate too: +z
          xi[0] = 0.0, xi[1] = 0.0, xi[2] = 1.0;
          norm = 1.0;
        }
      }
      for (int a = 0; a < 3; ++a) xi[a] /= norm;
    }

  for (int i = 0; i < size; ++i) {
    if (lower) out[i] = std::max(out[i], lower[i]);
    if (upper) out[i] = std::min(out[i], upper[i]);
  }
}

}  // namespace lobe
