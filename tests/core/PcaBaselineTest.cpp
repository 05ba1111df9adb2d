#include "lobe/baseline/PcaBaseline.h"

#include <gtest/gtest.h>

#include <Imath/half.h>
#include <Eigen/Core>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "BaselineTestUtil.h"
#include "lobe/btf/Btf.h"
#include "lobe/btf/Sampling.h"
#include "lobe/metrics/Metrics.h"
#include "lobe/util/Error.h"

namespace lobe::baseline {
namespace {

// Relative half rounding is 2^-11 at worst; rounding mean, weights and basis leaves a squared
// error of order 1e-7 of the signal, i.e. ~1e-5 percent. 1e-4 percent is "exact up to half".
constexpr double kHalfLevelPercent = 1e-4;

// Every channel exactly 1 mean^T + W B^T with rank(W B^T) = rank.
lobe::Btf makeLowRankBtf(int width, int height, int lights, int views, int rank, double scale,
                         unsigned seed) {
  lobe::Btf btf(width, height, makeSampling(lights, views));
  std::mt19937 rng(seed);
  const int T = btf.texelCount(), K = btf.pairCount();
  for (int c = 0; c < lobe::Btf::kChannels; ++c) {
    const Eigen::MatrixXd mean = randomMatrix(1, K, rng, 0.5, 1.5);
    const Eigen::MatrixXd W = randomMatrix(T, rank, rng, -0.5, 0.5);
    const Eigen::MatrixXd B = randomMatrix(K, rank, rng, -0.5, 0.5);
    const Eigen::MatrixXd M = scale * ((Eigen::MatrixXd::Ones(T, 1) * mean) + W * B.transpose());
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < K; ++k) btf.at(t, k, c) = float(M(t, k));
  }
  return btf;
}

lobe::Btf makeRandomBtf(int width, int height, int lights, int views, unsigned seed) {
  lobe::Btf btf(width, height, makeSampling(lights, views));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (float& x : btf.data()) x = u(rng);
  return btf;
}

// Channel c of the BTF as the T x K matrix M_c.
Eigen::MatrixXd channelMatrix(const lobe::Btf& btf, int c) {
  Eigen::MatrixXd m(btf.texelCount(), btf.pairCount());
  for (int t = 0; t < btf.texelCount(); ++t)
    for (int k = 0; k < btf.pairCount(); ++k) m(t, k) = btf.at(t, k, c);
  return m;
}

// Eckart-Young: the best rank-C error of the centred matrix is the sum of its discarded
// squared singular values. Computed with JacobiSVD, independently of the baseline's Gram path.
double optimalSeRatioPercent(const lobe::Btf& btf, int components) {
  double discarded = 0, reference = 0;
  for (int c = 0; c < lobe::Btf::kChannels; ++c) {
    const Eigen::MatrixXd M = channelMatrix(btf, c);
    reference += M.squaredNorm();
    const Eigen::MatrixXd X = M.rowwise() - M.colwise().mean();
    const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(X).singularValues();
    for (int i = components; i < sigma.size(); ++i) discarded += sigma(i) * sigma(i);
  }
  return 100.0 * discarded / reference;
}

TEST(PcaBaseline, BytesAndComponentsForBytesInvertEachOther) {
  EXPECT_EQ(pcaBytes(1024, 6561, 0), 6u * 6561u);
  EXPECT_EQ(pcaBytes(1024, 6561, 4), 6u * (6561u + 4u * (6561u + 1024u)));
  for (const auto& [T, K] : {std::pair{12, 36}, std::pair{1024, 6561}, std::pair{1, 1}}) {
    EXPECT_EQ(pcaComponentsForBytes(T, K, 0), 0);
    EXPECT_EQ(pcaComponentsForBytes(T, K, pcaBytes(T, K, 0) - 1), 0);  // mean does not fit
    for (int C = 0; C < 60; ++C) {
      EXPECT_EQ(pcaComponentsForBytes(T, K, pcaBytes(T, K, C)), C);
      EXPECT_EQ(pcaComponentsForBytes(T, K, pcaBytes(T, K, C + 1) - 1), C);
    }
  }
}

TEST(PcaBaseline, ExactRankRIsRecoveredWithRComponentsPairGram) {
  // T = 64 > K = 20: the K x K Gram path.
  const lobe::Btf btf = makeLowRankBtf(8, 8, 4, 5, 3, 1.0, 1);
  EXPECT_LT(evaluatePca(btf, 3).seRatioPercent, kHalfLevelPercent);
  EXPECT_GT(evaluatePca(btf, 2).seRatioPercent, 100 * kHalfLevelPercent);
}

TEST(PcaBaseline, ExactRankRIsRecoveredWithRComponentsTexelGram) {
  // T = 12 < K = 36: the T x T Gram path.
  const lobe::Btf btf = makeLowRankBtf(4, 3, 6, 6, 4, 1.0, 2);
  EXPECT_LT(evaluatePca(btf, 4).seRatioPercent, kHalfLevelPercent);
  EXPECT_GT(evaluatePca(btf, 3).seRatioPercent, 100 * kHalfLevelPercent);
}

TEST(PcaBaseline, ErrorIsNonIncreasingInComponents) {
  for (const lobe::Btf& btf : {makeRandomBtf(6, 5, 3, 4, 3), makeRandomBtf(3, 3, 5, 4, 4)}) {
    const int n = std::min(btf.texelCount(), btf.pairCount());
    double previous = evaluatePca(btf, 0).seRatioPercent;
    for (int C = 1; C <= n; ++C) {
      const double current = evaluatePca(btf, C).seRatioPercent;
      EXPECT_LE(current, previous + kHalfLevelPercent) << "C = " << C;
      previous = current;
    }
    EXPECT_LT(previous, kHalfLevelPercent);  // all components: exact up to half rounding
  }
}

TEST(PcaBaseline, ErrorEqualsTheDiscardedEigenvalues) {
  // Both Gram orientations: T = 30 > K = 12 and T = 9 < K = 20.
  for (const lobe::Btf& btf : {makeRandomBtf(6, 5, 3, 4, 5), makeRandomBtf(3, 3, 5, 4, 6)}) {
    for (int C = 0; C <= 5; ++C) {
      const double expected = optimalSeRatioPercent(btf, C);
      const double actual = evaluatePca(btf, C).seRatioPercent;
      EXPECT_NEAR(actual, expected, 1e-3 * expected + kHalfLevelPercent) << "C = " << C;
    }
  }
}

TEST(PcaBaseline, ZeroComponentsStoresTheHalfRoundedMean) {
  lobe::Btf btf(2, 1, makeSampling(2, 1));
  btf.data() = {0.1f, 0.2f, 0.3f, 1.0f, 2.0f, 3.0f, 0.3f, 0.4f, 0.5f, 3.0f, 2.0f, 1.0f};
  const lobe::Btf rec = pcaReconstruct(btf, 0);
  for (int k = 0; k < 2; ++k)
    for (int c = 0; c < 3; ++c) {
      const float mean = float(Imath::half(0.5f * (btf.at(0, k, c) + btf.at(1, k, c))));
      EXPECT_NEAR(rec.at(0, k, c), mean, 1e-6f);
      EXPECT_NEAR(rec.at(1, k, c), mean, 1e-6f);
    }
}

TEST(PcaBaseline, SingleTexelIsItsOwnMean) {
  const lobe::Btf btf = makeRandomBtf(1, 1, 4, 3, 8);
  for (int C : {0, 1, 5}) {
    const PcaResult result = evaluatePca(btf, C);
    EXPECT_LT(result.seRatioPercent, kHalfLevelPercent) << "C = " << C;
    EXPECT_LE(result.components, 1);
  }
}

TEST(PcaBaseline, TooManyComponentsAreClampedAndExact) {
  const lobe::Btf btf = makeRandomBtf(3, 2, 2, 2, 9);  // T = 6, K = 4
  const PcaResult result = evaluatePca(btf, 1000);
  EXPECT_EQ(result.components, 4);
  EXPECT_EQ(result.bytes, pcaBytes(6, 4, 4));
  EXPECT_LT(result.seRatioPercent, kHalfLevelPercent);
  // Factors are stored as half floats, so even all components are not float-exact
  // (float rounding alone would leave ~1e-12 percent).
  EXPECT_GT(result.seRatioPercent, 1e-8);
}

TEST(PcaBaseline, ResultReportsBytesAndCompression) {
  const lobe::Btf btf = makeRandomBtf(6, 5, 3, 4, 10);
  const PcaResult result = evaluatePca(btf, 2);
  EXPECT_EQ(result.components, 2);
  EXPECT_EQ(result.bytes, pcaBytes(30, 12, 2));
  EXPECT_DOUBLE_EQ(result.compressionRatio, double(btf.rawBytesHalf()) / double(result.bytes));
  const auto sums = lobe::metrics::compare(btf, pcaReconstruct(btf, 2));
  EXPECT_DOUBLE_EQ(result.seRatioPercent, lobe::metrics::seRatioPercent(sums));
  EXPECT_DOUBLE_EQ(result.psnrDb, lobe::metrics::psnrDb(sums));
  EXPECT_GT(result.psnrDb, 0.0);
}

TEST(PcaBaseline, BlackBtfGivesZeroErrorAndNoNaN) {
  const lobe::Btf btf(4, 4, makeSampling(3, 3));
  const lobe::Btf rec = pcaReconstruct(btf, 3);
  for (float x : rec.data()) EXPECT_EQ(x, 0.0f);
  const PcaResult result = evaluatePca(btf, 3);
  EXPECT_EQ(result.seRatioPercent, 0.0);
  EXPECT_EQ(result.psnrDb, 0.0);
}

TEST(PcaBaseline, LargeValuesStayWithinHalfRange) {
  // Values up to 4e4 (the raw data still fits half's 65504). Rows of X have norms near
  // sqrt(K) * 2400 ~ 7e4, so weights U Sigma with an orthonormal basis would overflow half;
  // the even split of Sigma keeps every factor near sqrt(sigma_1) ~ 1e3.
  const lobe::Btf btf = makeLowRankBtf(16, 16, 30, 30, 2, 20000.0, 11);
  const lobe::Btf rec = pcaReconstruct(btf, 2);
  for (float x : rec.data()) ASSERT_TRUE(std::isfinite(x));
  EXPECT_LT(evaluatePca(btf, 2).seRatioPercent, kHalfLevelPercent);
}

TEST(PcaBaseline, BadInputThrows) {
  const lobe::Btf btf = makeRandomBtf(2, 2, 2, 2, 12);
  EXPECT_THROW(evaluatePca(btf, -1), lobe::InputError);
  EXPECT_THROW(pcaReconstruct(lobe::Btf(), 1), lobe::InputError);
  lobe::Btf huge = makeRandomBtf(2, 2, 2, 2, 13);
  for (float& x : huge.data()) x *= 1e6f;  // beyond half's 65504: the mean itself overflows
  EXPECT_THROW(pcaReconstruct(huge, 1), lobe::InputError);
}

}  // namespace
}  // namespace lobe::baseline
