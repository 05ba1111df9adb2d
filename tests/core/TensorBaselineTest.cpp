#include "lobe/baseline/TensorBaseline.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "BaselineTestUtil.h"
#include "lobe/btf/Btf.h"
#include "lobe/btf/Sampling.h"
#include "lobe/util/Error.h"

namespace lobe::baseline {
namespace {

// Relative half rounding is 2^-11 at worst; rounding factors and core leaves a squared error of
// order 1e-7 of the signal, i.e. ~1e-5 percent. 1e-4 percent is "exact up to half".
constexpr double kHalfLevelPercent = 1e-4;

// X(v, l, c, t) = sum G(i, j, cc, r) A(v, i) B(l, j) C(c, cc) D(t, r) with random, non-orthogonal
// factors: multilinear ranks exactly `ranks` (with probability one).
lobe::Btf makeTuckerBtf(int width, int height, int lights, int views, const TuckerRanks& ranks,
                        double scale, unsigned seed) {
  lobe::Btf btf(width, height, makeSampling(lights, views));
  std::mt19937 rng(seed);
  const int Rv = ranks.view, Rl = ranks.light, Rc = ranks.colour, Rt = ranks.texel;
  const Eigen::MatrixXd A = randomMatrix(views, Rv, rng, -1, 1);
  const Eigen::MatrixXd B = randomMatrix(lights, Rl, rng, -1, 1);
  const Eigen::MatrixXd C = randomMatrix(3, Rc, rng, -1, 1);
  const Eigen::MatrixXd D = randomMatrix(btf.texelCount(), Rt, rng, -1, 1);
  const Eigen::MatrixXd G = randomMatrix(Rv * Rl * Rc, Rt, rng, -1, 1);
  for (int t = 0; t < btf.texelCount(); ++t)
    for (int v = 0; v < views; ++v)
      for (int l = 0; l < lights; ++l)
        for (int c = 0; c < 3; ++c) {
          double x = 0;
          for (int i = 0; i < Rv; ++i)
            for (int j = 0; j < Rl; ++j)
              for (int cc = 0; cc < Rc; ++cc)
                for (int r = 0; r < Rt; ++r)
                  x += G((i * Rl + j) * Rc + cc, r) * A(v, i) * B(l, j) * C(c, cc) * D(t, r);
          btf.at(t, v * lights + l, c) = float(scale * x);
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

// SE ratio of two BTFs, summed here rather than through lobe::metrics.
double seRatioPercentByHand(const lobe::Btf& rho, const lobe::Btf& rhoHat) {
  double error = 0, reference = 0;
  for (std::size_t i = 0; i < rho.data().size(); ++i) {
    const double d = double(rho.data()[i]) - double(rhoHat.data()[i]);
    error += d * d;
    reference += double(rho.data()[i]) * rho.data()[i];
  }
  return 100.0 * error / reference;
}

// Mode-n unfoldings of X(v, l, c, t), built element by element.
Eigen::MatrixXd unfolding(const lobe::Btf& btf, int mode) {
  const int V = btf.sampling().viewCount(), L = btf.sampling().lightCount(), T = btf.texelCount();
  const int dims[4] = {V, L, 3, T};
  Eigen::MatrixXd M(dims[mode], V * L * 3 * T / dims[mode]);
  std::vector<int> column(4, 0);
  for (int t = 0; t < T; ++t)
    for (int v = 0; v < V; ++v)
      for (int l = 0; l < L; ++l)
        for (int c = 0; c < 3; ++c) {
          const int index[4] = {v, l, c, t};
          int col = 0;
          for (int n = 0; n < 4; ++n)
            if (n != mode) col = col * dims[n] + index[n];
          M(index[mode], col) = btf.at(t, v * L + l, c);
        }
  return M;
}

// The error (percent, before any rounding) of the HOSVD factors of the view, light and colour
// modes with the best texel factor for them, computed with JacobiSVD on explicit unfoldings: the
// model the baseline fits when it runs no HOOI sweep.
double hosvdSeRatioPercent(const lobe::Btf& btf, const TuckerRanks& r) {
  const int V = btf.sampling().viewCount(), L = btf.sampling().lightCount(), T = btf.texelCount();
  auto leading = [&](int mode, int rank) {
    return Eigen::JacobiSVD<Eigen::MatrixXd>(unfolding(btf, mode), Eigen::ComputeThinU)
        .matrixU()
        .leftCols(rank)
        .eval();
  };
  const Eigen::MatrixXd Uv = leading(0, r.view), Ul = leading(1, r.light),
                        Uc = leading(2, r.colour);
  Eigen::MatrixXd Y = Eigen::MatrixXd::Zero(T, r.view * r.light * r.colour);
  double energy = 0;
  for (int t = 0; t < T; ++t)
    for (int v = 0; v < V; ++v)
      for (int l = 0; l < L; ++l)
        for (int c = 0; c < 3; ++c) {
          const double x = btf.at(t, v * L + l, c);
          energy += x * x;
          for (int i = 0; i < r.view; ++i)
            for (int j = 0; j < r.light; ++j)
              for (int cc = 0; cc < r.colour; ++cc)
                Y(t, (i * r.light + j) * r.colour + cc) += x * Uv(v, i) * Ul(l, j) * Uc(c, cc);
        }
  const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(Y).singularValues();
  double kept = 0;
  for (int i = 0; i < std::min<int>(r.texel, int(sigma.size())); ++i) kept += sigma(i) * sigma(i);
  return 100.0 * (energy - kept) / energy;
}

TEST(TensorBaseline, BytesCountFactorsAndCoreAsHalves) {
  EXPECT_EQ(tensorBytes(1024, 81, 81, {}), 0u);
  EXPECT_EQ(tensorBytes(1024, 81, 81, {2, 3, 1, 4}),
            2u * (81u * 2u + 81u * 3u + 3u * 1u + 1024u * 4u + 2u * 3u * 1u * 4u));
  EXPECT_EQ(tensorBytes(30, 5, 6, {5, 6, 3, 30}), 2u * (25u + 36u + 9u + 900u + 90u * 30u));
}

TEST(TensorBaseline, KnownMultilinearRanksAreRecoveredExactly) {
  const TuckerRanks truth{2, 3, 2, 4};
  const lobe::Btf btf = makeTuckerBtf(6, 5, 6, 5, truth, 1.0, 1);  // T 30, L 6, V 5
  const TensorResult exact = evaluateTensor(btf, truth);
  EXPECT_EQ(exact.ranks, truth);
  EXPECT_LT(exact.seRatioPercent, kHalfLevelPercent);
  TensorSettings hooi;
  hooi.hooiIterations = 2;
  EXPECT_LT(evaluateTensor(btf, truth, hooi).seRatioPercent, kHalfLevelPercent);
  // One rank fewer in any mode loses a component that carries energy.
  for (TuckerRanks fewer : {TuckerRanks{1, 3, 2, 4}, TuckerRanks{2, 2, 2, 4},
                            TuckerRanks{2, 3, 1, 4}, TuckerRanks{2, 3, 2, 3}})
    EXPECT_GT(evaluateTensor(btf, fewer).seRatioPercent, 100 * kHalfLevelPercent)
        << fewer.view << "x" << fewer.light << "x" << fewer.colour << "x" << fewer.texel;
}

TEST(TensorBaseline, SearchFindsTheKnownRanksWhenTheBudgetAllows) {
  const TuckerRanks truth{2, 3, 2, 4};
  const lobe::Btf btf = makeTuckerBtf(6, 5, 6, 5, truth, 1.0, 2);
  // Every larger model is exact too; the smallest exact one is the truth.
  const std::size_t budget = 10 * tensorBytes(30, 5, 6, truth);
  EXPECT_EQ(tensorRanksForBytes(btf, budget), truth);
  const TensorResult r = evaluateTensorForBytes(btf, budget);
  EXPECT_EQ(r.ranks, truth);
  EXPECT_EQ(r.bytes, tensorBytes(30, 5, 6, truth));
  EXPECT_LT(r.seRatioPercent, kHalfLevelPercent);
}

TEST(TensorBaseline, LargeValuesStayWithinHalfRange) {
  // The core of orthonormal factors would hold sigma_1 ~ ||X|| ~ 1e6, far past half's 65504;
  // balanced magnitudes keep every stored number near (sigma_1)^(1/5).
  const TuckerRanks truth{2, 2, 1, 3};
  const lobe::Btf btf = makeTuckerBtf(16, 16, 12, 10, truth, 4000.0, 3);
  const lobe::Btf rec = tensorReconstruct(btf, truth);
  for (float x : rec.data()) ASSERT_TRUE(std::isfinite(x));
  EXPECT_LT(evaluateTensor(btf, truth).seRatioPercent, kHalfLevelPercent);
}

TEST(TensorBaseline, SeRatioEqualsTheErrorOfTheExplicitReconstruction) {
  const lobe::Btf btf = makeRandomBtf(6, 5, 4, 5, 4);
  for (const TuckerRanks r :
       {TuckerRanks{1, 1, 1, 1}, TuckerRanks{3, 2, 2, 5}, TuckerRanks{5, 4, 3, 30}}) {
    const TensorResult result = evaluateTensor(btf, r);
    EXPECT_NEAR(result.seRatioPercent, seRatioPercentByHand(btf, tensorReconstruct(btf, r)),
                1e-9 * result.seRatioPercent);
  }
}

TEST(TensorBaseline, WithoutHooiTheErrorIsTheIndependentHosvdError) {
  TensorSettings hosvd, hooi;
  hosvd.hooiIterations = 0;
  hooi.hooiIterations = 2;
  double largestGain = 0;
  for (const lobe::Btf& btf : {makeRandomBtf(6, 5, 4, 5, 5), makeRandomBtf(2, 2, 7, 3, 6)}) {
    for (const TuckerRanks r : {TuckerRanks{1, 1, 1, 1}, TuckerRanks{2, 3, 1, 2},
                                TuckerRanks{3, 2, 2, 4}, TuckerRanks{2, 2, 3, 3}}) {
      const double expected = hosvdSeRatioPercent(btf, clampTuckerRanks(btf, r));
      const double actual = evaluateTensor(btf, r, hosvd).seRatioPercent;
      EXPECT_NEAR(actual, expected, 1e-3 * expected + kHalfLevelPercent)
          << r.view << "x" << r.light << "x" << r.colour << "x" << r.texel;
      // HOOI sweeps start from the HOSVD and never raise the error (beyond half rounding).
      const double refined = evaluateTensor(btf, r, hooi).seRatioPercent;
      EXPECT_LE(refined, actual + kHalfLevelPercent);
      largestGain = std::max(largestGain, actual - refined);
    }
  }
  // The HOSVD is not optimal on generic data: somewhere the sweeps gain well past rounding.
  EXPECT_GT(largestGain, 100 * kHalfLevelPercent);
}

TEST(TensorBaseline, ErrorFallsWithTheBudgetAndBytesStayWithinIt) {
  for (const lobe::Btf& btf : {makeRandomBtf(6, 5, 4, 5, 7), makeRandomBtf(8, 8, 6, 6, 8)}) {
    const std::size_t full = btf.rawBytesHalf();
    double previous = 100.0;
    for (std::size_t budget = 16; budget <= 2 * full; budget = budget * 3 / 2) {
      const TensorResult r = evaluateTensorForBytes(btf, budget);
      EXPECT_LE(r.bytes, budget);
      EXPECT_EQ(r.bytes, tensorBytes(btf.texelCount(), btf.sampling().viewCount(),
                                     btf.sampling().lightCount(), r.ranks));
      EXPECT_LE(r.seRatioPercent, previous + kHalfLevelPercent) << "budget " << budget;
      EXPECT_TRUE(std::isfinite(r.seRatioPercent));
      previous = r.seRatioPercent;
    }
    // Twice the raw bytes buy the full ranks: exact up to half rounding.
    EXPECT_LT(previous, kHalfLevelPercent);
  }
}

TEST(TensorBaseline, TooSmallABudgetGivesTheEmptyModel) {
  const lobe::Btf btf = makeRandomBtf(4, 4, 3, 3, 9);
  const std::size_t smallest = tensorBytes(16, 3, 3, {1, 1, 1, 1});
  EXPECT_EQ(tensorRanksForBytes(btf, smallest - 1), TuckerRanks{});
  const TensorResult empty = evaluateTensorForBytes(btf, smallest - 1);
  EXPECT_EQ(empty.bytes, 0u);
  EXPECT_DOUBLE_EQ(empty.seRatioPercent, 100.0);
  EXPECT_EQ(tensorRanksForBytes(btf, smallest), (TuckerRanks{1, 1, 1, 1}));
}

TEST(TensorBaseline, BlackBtfGivesZeroErrorAndNoNaN) {
  const lobe::Btf btf(4, 4, makeSampling(3, 3));
  const lobe::Btf rec = tensorReconstruct(btf, {2, 2, 2, 3});
  for (float x : rec.data()) EXPECT_EQ(x, 0.0f);
  const TensorResult r = evaluateTensor(btf, {2, 2, 2, 3});
  EXPECT_EQ(r.seRatioPercent, 0.0);
  EXPECT_EQ(r.psnrDb, 0.0);
  const TensorResult searched = evaluateTensorForBytes(btf, 100000);
  EXPECT_EQ(searched.seRatioPercent, 0.0);
  EXPECT_EQ(searched.bytes, 0u);  // nothing is worth storing
}

TEST(TensorBaseline, SingleTexelIsExactWithOneTexelRank) {
  const lobe::Btf btf = makeRandomBtf(1, 1, 4, 3, 10);
  const TensorResult r = evaluateTensor(btf, {3, 4, 3, 5});
  EXPECT_EQ(r.ranks, (TuckerRanks{3, 4, 3, 1}));  // Rt <= T = 1
  EXPECT_LT(r.seRatioPercent, kHalfLevelPercent);
  const TensorResult searched = evaluateTensorForBytes(btf, 1 << 20);
  EXPECT_TRUE(std::isfinite(searched.seRatioPercent));
  EXPECT_LT(searched.seRatioPercent, kHalfLevelPercent);
}

TEST(TensorBaseline, RanksBeyondTheDimensionsAreClampedAndExact) {
  const lobe::Btf btf = makeRandomBtf(3, 2, 2, 2, 11);  // T 6, L 2, V 2
  const TensorResult r = evaluateTensor(btf, {100, 100, 100, 1000});
  EXPECT_EQ(r.ranks, (TuckerRanks{2, 2, 3, 6}));
  EXPECT_EQ(r.bytes, tensorBytes(6, 2, 2, {2, 2, 3, 6}));
  EXPECT_LT(r.seRatioPercent, kHalfLevelPercent);
  EXPECT_GT(r.seRatioPercent, 1e-8);  // stored as half floats: not float-exact
  const lobe::Btf rec = tensorReconstruct(btf, {100, 100, 100, 1000});
  for (float x : rec.data()) ASSERT_TRUE(std::isfinite(x));
  // Any zero rank is the empty model.
  EXPECT_EQ(clampTuckerRanks(btf, {2, 0, 3, 6}), TuckerRanks{});
}

TEST(TensorBaseline, BadInputThrows) {
  const lobe::Btf btf = makeRandomBtf(2, 2, 2, 2, 12);
  EXPECT_THROW(evaluateTensor(btf, {-1, 1, 1, 1}), lobe::InputError);
  EXPECT_THROW(tensorReconstruct(lobe::Btf(), {1, 1, 1, 1}), lobe::InputError);
  EXPECT_THROW(tensorRanksForBytes(lobe::Btf(), 1000), lobe::InputError);
  TensorSettings tiny;
  tiny.maxCoreSlice = 3;
  EXPECT_THROW(tensorReconstruct(btf, {2, 2, 1, 1}, tiny), lobe::InputError);
  lobe::Btf huge = makeRandomBtf(2, 2, 2, 2, 13);
  // Balancing brings every stored number near sigma_1^(1/5); at 1e30 that is ~1e6, past 65504.
  for (float& x : huge.data()) x *= 1e30f;
  EXPECT_THROW(tensorReconstruct(huge, {1, 1, 1, 1}), lobe::InputError);
}

}  // namespace
}  // namespace lobe::baseline
