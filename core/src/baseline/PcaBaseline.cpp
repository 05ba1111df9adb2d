#include "lobe/baseline/PcaBaseline.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Imath/half.h>
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

#include "lobe/metrics/Metrics.h"
#include "lobe/util/Error.h"

namespace lobe::baseline {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Rows (texels) and columns (pairs) are streamed in blocks of this many, so no full T x K
// double copy of a channel is ever held (UBO2003: 65536 x 6561 doubles would be 3.4 GB).
constexpr int kBlock = 256;

// The half-float factors of one channel: M_c ~ 1 mean^T + weights * basis^T.
struct ChannelFactors {
  VectorXd mean;     // K
  MatrixXd basis;    // K x C'
  MatrixXd weights;  // T x C'
};

double roundHalf(double x) {
  return double(float(Imath::half(float(x))));
}

template <typename Matrix>
void roundThroughHalf(Matrix& m) {
  m = m.unaryExpr([](double x) { return roundHalf(x); });
}

// Half overflows to inf past 65504. Data that large cannot be stored as half floats at all (the
// raw size assumes it can), so it is rejected rather than reconstructed as inf.
template <typename Matrix>
void requireHalfRange(const lobe::Btf& btf, const Matrix& m) {
  if (!m.allFinite())
    throw lobe::InputError("PCA of '" + btf.name +
                           "': values exceed the half-float range (65504); rescale the BTF");
}

VectorXd columnMean(const lobe::Btf& btf, int c) {
  VectorXd mean = VectorXd::Zero(btf.pairCount());
  for (int t = 0; t < btf.texelCount(); ++t)
    for (int k = 0; k < btf.pairCount(); ++k) mean(k) += btf.at(t, k, c);
  return mean / double(btf.texelCount());
}

// Rows [t0, t1) x columns [k0, k1) of M_c - 1 mean^T.
RowMatrixXd centeredBlock(const lobe::Btf& btf, int c, const VectorXd& mean, int t0, int t1, int k0,
                          int k1) {
  RowMatrixXd x(t1 - t0, k1 - k0);
  for (int t = t0; t < t1; ++t)
    for (int k = k0; k < k1; ++k) x(t - t0, k - k0) = double(btf.at(t, k, c)) - mean(k);
  return x;
}

// The principal basis of X = M_c - 1 mean^T, scaled as V Sigma^(1/2) (X = U Sigma V^T).
//
// Why the Gram matrix and SelfAdjointEigenSolver rather than BDCSVD of X: with n = min(T, K)
// the Gram costs T K n / 2 multiply-adds (a symmetric rank update, streamed in blocks) plus an
// O(n^3) n x n eigensolve, whereas bidiagonalising the T x K matrix costs ~4 T K n and needs X
// in memory. Measured for T = 1024, K = 6561 (one channel, one core): Gram 0.16 s + eigensolve
// 0.60 s, against 3.4 s for BDCSVD with thin U and V. Squaring the condition number is harmless
// here: the kept eigenvalues are accurate to ~n eps lambda_max in double, far below the half
// rounding (2^-11) applied afterwards.
//
// Why Sigma^(1/2) on both sides: half floats overflow at 65504. Splitting Sigma evenly keeps
// basis and weights both near sqrt(sigma_1) in size, the widest range for given data.
MatrixXd principalBasis(const lobe::Btf& btf, int c, const VectorXd& mean, int components) {
  const int T = btf.texelCount(), K = btf.pairCount();
  const bool pairGram = K <= T;  // G = X^T X (K x K), else G = X X^T (T x T)
  const int n = pairGram ? K : T;

  MatrixXd G = MatrixXd::Zero(n, n);
  if (pairGram) {
    for (int t0 = 0; t0 < T; t0 += kBlock) {
      const RowMatrixXd x = centeredBlock(btf, c, mean, t0, std::min(T, t0 + kBlock), 0, K);
      G.selfadjointView<Eigen::Lower>().rankUpdate(x.transpose());
    }
  } else {
    for (int k0 = 0; k0 < K; k0 += kBlock) {
      const RowMatrixXd x = centeredBlock(btf, c, mean, 0, T, k0, std::min(K, k0 + kBlock));
      G.selfadjointView<Eigen::Lower>().rankUpdate(x);
    }
  }
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eigen(G);  // reads the lower triangle
  const VectorXd& lambda = eigen.eigenvalues();            // ascending, lambda_i = sigma_i^2

  // An eigenvalue below the solver's absolute accuracy (~n eps lambda_max) is numerically zero:
  // its direction is noise, and dividing by its sigma below would blow it up.
  const double lambdaMax = lambda(n - 1);
  const double tolerance =
      std::max(0.0, double(n) * std::numeric_limits<double>::epsilon() * lambdaMax);
  int kept = 0;
  while (kept < components && lambda(n - 1 - kept) > tolerance) ++kept;

  // Eigen orders eigenvalues ascending: component i is column n - 1 - i.
  const MatrixXd top = eigen.eigenvectors().rightCols(kept).rowwise().reverse();
  VectorXd sqrtSigma(kept);
  for (int i = 0; i < kept; ++i) sqrtSigma(i) = std::sqrt(std::sqrt(lambda(n - 1 - i)));
  if (pairGram) return top * sqrtSigma.asDiagonal();  // V Sigma^(1/2)

  // top = U; V Sigma^(1/2) = X^T U Sigma^(-1/2), one block of pairs (rows of V) at a time.
  MatrixXd basis(K, kept);
  const VectorXd invSqrtSigma = sqrtSigma.cwiseInverse();
  tbb::parallel_for(0, (K + kBlock - 1) / kBlock, [&](int block) {
    const int k0 = block * kBlock, k1 = std::min(K, k0 + kBlock);
    const RowMatrixXd x = centeredBlock(btf, c, mean, 0, T, k0, k1);
    basis.middleRows(k0, k1 - k0) = x.transpose() * top * invSqrtSigma.asDiagonal();
  });
  return basis;
}

// Mean, basis and weights of one channel, each rounded through half as it would be stored.
// The weights are the least-squares fit of M_c - 1 mean~^T on the rounded basis B~, i.e.
// W = X~ B~ (B~^T B~)^-1, so rounding the mean and basis costs as little error as it can.
ChannelFactors fitChannel(const lobe::Btf& btf, int c, int components) {
  const int T = btf.texelCount();
  ChannelFactors f;
  f.mean = columnMean(btf, c);
  f.basis =
      components > 0 ? principalBasis(btf, c, f.mean, components) : MatrixXd(btf.pairCount(), 0);
  roundThroughHalf(f.mean);
  roundThroughHalf(f.basis);
  requireHalfRange(btf, f.mean);
  requireHalfRange(btf, f.basis);

  const int kept = int(f.basis.cols());
  f.weights.resize(T, kept);
  if (kept == 0) return f;
  // LDLT's solve zeroes the solution along a zero pivot (a basis column that rounded to zero),
  // so a degenerate basis gives zero weights instead of inf.
  const Eigen::LDLT<MatrixXd> normal(f.basis.transpose() * f.basis);
  tbb::parallel_for(0, (T + kBlock - 1) / kBlock, [&](int block) {
    const int t0 = block * kBlock, t1 = std::min(T, t0 + kBlock);
    const RowMatrixXd x = centeredBlock(btf, c, f.mean, t0, t1, 0, btf.pairCount());
    const MatrixXd xB = x * f.basis;
    f.weights.middleRows(t0, t1 - t0) = normal.solve(xB.transpose()).transpose();
  });
  roundThroughHalf(f.weights);
  requireHalfRange(btf, f.weights);
  return f;
}

int clampComponents(const lobe::Btf& btf, int components) {
  if (components < 0)
    throw lobe::InputError("PCA component count must be >= 0, got " + std::to_string(components));
  if (btf.texelCount() <= 0 || btf.pairCount() <= 0)
    throw lobe::InputError("cannot run PCA on an empty BTF '" + btf.name + "'");
  return std::min({components, btf.texelCount(), btf.pairCount()});
}

}  // namespace

std::size_t pcaBytes(int texels, int pairs, int components) {
  const std::size_t T = std::size_t(texels), K = std::size_t(pairs);
  return lobe::Btf::kChannels * 2 * (K + std::size_t(components) * (K + T));
}

int pcaComponentsForBytes(int texels, int pairs, std::size_t bytes) {
  const std::size_t T = std::size_t(texels), K = std::size_t(pairs);
  const std::size_t numbers = bytes / (lobe::Btf::kChannels * 2);
  if (numbers <= K || K + T == 0) return 0;
  const std::size_t C = (numbers - K) / (K + T);
  return int(std::min<std::size_t>(C, std::size_t(std::numeric_limits<int>::max())));
}

lobe::Btf pcaReconstruct(const lobe::Btf& btf, int components) {
  const int C = clampComponents(btf, components);
  std::array<ChannelFactors, lobe::Btf::kChannels> factors;
  tbb::parallel_for(0, lobe::Btf::kChannels, [&](int c) { factors[c] = fitChannel(btf, c, C); });

  lobe::Btf out(btf.width(), btf.height(), btf.sampling());
  out.name = btf.name + " (PCA, C=" + std::to_string(C) + ")";
  const int T = btf.texelCount(), K = btf.pairCount();
  tbb::parallel_for(0, (T + kBlock - 1) / kBlock, [&](int block) {
    const int t0 = block * kBlock, t1 = std::min(T, t0 + kBlock);
    for (int c = 0; c < lobe::Btf::kChannels; ++c) {
      const ChannelFactors& f = factors[c];
      const MatrixXd rows = f.weights.middleRows(t0, t1 - t0) * f.basis.transpose();
      for (int t = t0; t < t1; ++t)
        for (int k = 0; k < K; ++k) out.at(t, k, c) = float(f.mean(k) + rows(t - t0, k));
    }
  });
  return out;
}

PcaResult evaluatePca(const lobe::Btf& btf, int components) {
  const int C = clampComponents(btf, components);
  const lobe::metrics::ErrorSums sums = lobe::metrics::compare(btf, pcaReconstruct(btf, C));
  PcaResult result;
  result.components = C;
  result.bytes = pcaBytes(btf.texelCount(), btf.pairCount(), C);
  result.seRatioPercent = lobe::metrics::seRatioPercent(sums);
  result.psnrDb = lobe::metrics::psnrDb(sums);
  result.compressionRatio = lobe::metrics::compressionRatio(btf.rawBytesHalf(), result.bytes);
  return result;
}

}  // namespace lobe::baseline
