#include "lobe/metrics/Metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/btf/Sampling.h"
#include "lobe/util/Error.h"

namespace lobe::metrics {
namespace {

lobe::Sampling makeSampling(int lights, int views) {
  std::vector<lobe::Direction> l, v;
  for (int i = 0; i < lights; ++i) l.push_back(lobe::Direction::fromDegrees(10.0 * i, 30.0 * i));
  for (int i = 0; i < views; ++i) v.push_back(lobe::Direction::fromDegrees(15.0 * i, 45.0 * i));
  return lobe::Sampling(std::move(l), std::move(v));
}

ErrorSums sumsOf(const std::vector<float>& reference, const std::vector<float>& approximation) {
  ErrorSums sums;
  for (std::size_t i = 0; i < reference.size(); ++i) sums.add(reference[i], approximation[i]);
  return sums;
}

TEST(Metrics, SeRatioAndPsnrMatchHandComputedValues) {
  // err = 0.5^2 + 0 + 1^2 = 1.25, ref = 1 + 4 + 9 = 14, peak = 3, MSE = 1.25 / 3.
  const ErrorSums sums = sumsOf({1.0f, -2.0f, 3.0f}, {1.5f, -2.0f, 2.0f});
  EXPECT_DOUBLE_EQ(sums.squaredError, 1.25);
  EXPECT_DOUBLE_EQ(sums.squaredReference, 14.0);
  EXPECT_DOUBLE_EQ(sums.peak, 3.0);
  EXPECT_EQ(sums.count, 3);
  EXPECT_NEAR(seRatioPercent(sums), 100.0 * 1.25 / 14.0, 1e-12);
  EXPECT_NEAR(psnrDb(sums), 10.0 * std::log10(9.0 / (1.25 / 3.0)), 1e-12);
}

TEST(Metrics, PeakIsTheLargestMagnitudeIncludingNegatives) {
  const ErrorSums sums = sumsOf({0.5f, -4.0f, 2.0f}, {0.0f, 0.0f, 0.0f});
  EXPECT_DOUBLE_EQ(sums.peak, 4.0);
}

TEST(Metrics, MergeEqualsAddingEverySample) {
  const std::vector<float> r = {0.1f, 0.7f, -0.3f, 2.5f, 1.25f};
  const std::vector<float> a = {0.2f, 0.5f, -0.1f, 2.0f, 1.0f};
  ErrorSums left = sumsOf({r[0], r[1]}, {a[0], a[1]});
  left.merge(sumsOf({r[2], r[3], r[4]}, {a[2], a[3], a[4]}));
  const ErrorSums all = sumsOf(r, a);
  EXPECT_DOUBLE_EQ(left.squaredError, all.squaredError);
  EXPECT_DOUBLE_EQ(left.squaredReference, all.squaredReference);
  EXPECT_DOUBLE_EQ(left.peak, all.peak);
  EXPECT_EQ(left.count, all.count);
}

TEST(Metrics, BlackReferenceGivesFiniteValuesNotNaN) {
  const ErrorSums exact = sumsOf({0.0f, 0.0f}, {0.0f, 0.0f});
  EXPECT_EQ(seRatioPercent(exact), 0.0);
  EXPECT_EQ(psnrDb(exact), 0.0);
  const ErrorSums wrong = sumsOf({0.0f, 0.0f}, {0.5f, 0.0f});
  EXPECT_EQ(seRatioPercent(wrong), 100.0);
  EXPECT_EQ(psnrDb(wrong), 0.0);
  EXPECT_EQ(seRatioPercent(ErrorSums{}), 0.0);
  EXPECT_EQ(psnrDb(ErrorSums{}), 0.0);
}

TEST(Metrics, ExactReconstructionPsnrIsTheFiniteCap) {
  const ErrorSums sums = sumsOf({1.0f, 2.0f}, {1.0f, 2.0f});
  EXPECT_EQ(seRatioPercent(sums), 0.0);
  EXPECT_TRUE(std::isfinite(psnrDb(sums)));
  EXPECT_EQ(psnrDb(sums), kPsnrCapDb);
}

TEST(Metrics, CompressionRatio) {
  EXPECT_DOUBLE_EQ(compressionRatio(100, 25), 4.0);
  EXPECT_DOUBLE_EQ(compressionRatio(10, 4), 2.5);
  EXPECT_EQ(compressionRatio(10, 0), 0.0);
}

TEST(Metrics, ParameterCountsFollowModelMd) {
  EXPECT_EQ(parameterCountPerTexel(8, 3), 102u);  // docs/MODEL.md: 24 + 48 + 24 + 6
  EXPECT_EQ(parameterCountPerTexel(1, 1), 8u);    // 3 + 2 + 1 + 2
  EXPECT_EQ(parameterCountPerTexel(4, 5), 12u + 40u + 20u + 10u);
  EXPECT_EQ(parameterBytes(10, 8, 3), 2040u);
  EXPECT_EQ(parameterBytes(256 * 256, 8, 3), std::size_t(256 * 256) * 102 * 2);
}

TEST(Metrics, CompareAndPerTexelOnASmallBtf) {
  lobe::Btf reference(2, 1, makeSampling(2, 1));  // 2 texels x 2 pairs x 3 channels
  lobe::Btf approximation(2, 1, makeSampling(2, 1));
  const std::vector<float> r = {1, 2, 3, 4, 5, 6, 0, 0, 0, 0, 0, 1};
  const std::vector<float> a = {1, 2, 3, 4, 5, 4, 0, 0, 0, 0, 0, 0};
  reference.data() = r;
  approximation.data() = a;

  const ErrorSums sums = compare(reference, approximation);
  EXPECT_DOUBLE_EQ(sums.squaredError, 4.0 + 1.0);
  EXPECT_DOUBLE_EQ(sums.squaredReference, 91.0 + 1.0);
  EXPECT_DOUBLE_EQ(sums.peak, 6.0);
  EXPECT_EQ(sums.count, 12);
  EXPECT_NEAR(seRatioPercent(sums), 100.0 * 5.0 / 92.0, 1e-12);

  const std::vector<double> perTexel = perTexelSeRatioPercent(reference, approximation);
  ASSERT_EQ(perTexel.size(), 2u);
  EXPECT_NEAR(perTexel[0], 100.0 * 4.0 / 91.0, 1e-12);
  EXPECT_NEAR(perTexel[1], 100.0, 1e-12);  // all of texel 1's energy is lost
}

TEST(Metrics, CompareMatchesASerialSumOnALargerBtf) {
  lobe::Btf reference(17, 13, makeSampling(5, 4));  // enough texels for several TBB tasks
  lobe::Btf approximation(17, 13, makeSampling(5, 4));
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (float& x : reference.data()) x = u(rng);
  for (std::size_t i = 0; i < reference.data().size(); ++i)
    approximation.data()[i] = reference.data()[i] + 0.1f * u(rng);

  const ErrorSums serial = sumsOf(reference.data(), approximation.data());
  const ErrorSums parallel = compare(reference, approximation);
  EXPECT_EQ(parallel.count, serial.count);
  EXPECT_NEAR(parallel.squaredError, serial.squaredError, 1e-12 * serial.squaredError);
  EXPECT_NEAR(parallel.squaredReference, serial.squaredReference, 1e-12 * serial.squaredReference);
  EXPECT_DOUBLE_EQ(parallel.peak, serial.peak);

  const ErrorSums again = compare(reference, approximation);
  EXPECT_EQ(again.squaredError, parallel.squaredError);  // deterministic reduction
}

TEST(Metrics, ShapeMismatchThrows) {
  const lobe::Btf a(2, 2, makeSampling(2, 1));
  const lobe::Btf b(2, 1, makeSampling(2, 1));
  const lobe::Btf c(2, 2, makeSampling(3, 1));
  EXPECT_THROW(compare(a, b), lobe::InputError);
  EXPECT_THROW(compare(a, c), lobe::InputError);
  EXPECT_THROW(perTexelSeRatioPercent(a, b), lobe::InputError);
}

}  // namespace
}  // namespace lobe::metrics
