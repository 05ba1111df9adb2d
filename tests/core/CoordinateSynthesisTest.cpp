// Section 6.3's coordinate map S (synth/CoordinateSynthesis.h): determinism for a
// seed and any thread count, periodicity when asked, coordinates in range, less
// repetition than plain tiling and the sample's statistics on a generated material.

#include "lobe/synth/CoordinateSynthesis.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>

#include "lobe/btf/Btf.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"

namespace lobe::synth {
namespace {

// The default sample at 16 x 16 texels on a coarse sampling (quick), its features.
const FeatureImage& defaultFeatures() {
  static const FeatureImage f = [] {
    std::vector<Direction> dirs;
    for (double t : {0.0, 30.0, 60.0})
      for (double p : {0.0, 120.0, 240.0}) dirs.push_back(Direction::fromDegrees(t, p));
    MaterialSpec spec;
    spec.width = spec.height = 16;
    return appearanceFeatures(generate(spec, Sampling(dirs, dirs)));
  }();
  return f;
}

SynthesisSettings surface(int w, int h, std::uint64_t seed = 1, bool periodic = true) {
  SynthesisSettings s;
  s.width = w;
  s.height = h;
  s.seed = seed;
  s.periodic = periodic;
  return s;
}

// The surface as the image of feature 0 seen through S.
std::vector<float> throughMap(const CoordinateMap& m, const FeatureImage& f) {
  std::vector<float> image(std::size_t(m.width) * m.height);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      image[std::size_t(y) * m.width + x] = f.at(m.x(x, y), m.y(x, y))[0];
  return image;
}

// Mean squared difference of feature vectors between surface neighbours (x, y) and
// (x + 1, y) against the sample's own neighbours: 0 where S is coherent.
double seamError(const CoordinateMap& m, const FeatureImage& f, int x0, int x1) {
  double sum = 0.0;
  for (int y = 0; y < m.height; ++y) {
    const int ax = m.x(x0, y), ay = m.y(x0, y), bx = m.x(x1, y), by = m.y(x1, y);
    const float* expected = f.at((ax + 1) % f.width, ay);
    const float* shown = f.at(bx, by);
    for (int c = 0; c < f.dims; ++c)
      sum += double(expected[c] - shown[c]) * (expected[c] - shown[c]);
  }
  return sum / m.height;
}

TEST(CoordinateSynthesis, IsDeterministicForASeed) {
  const CoordinateMap a = synthesizeCoordinates(defaultFeatures(), surface(40, 24, 7));
  const CoordinateMap b = synthesizeCoordinates(defaultFeatures(), surface(40, 24, 7));
  const CoordinateMap c = synthesizeCoordinates(defaultFeatures(), surface(40, 24, 8));
  EXPECT_EQ(a.xy, b.xy);
  EXPECT_NE(a.xy, c.xy);
  EXPECT_EQ(a.width, 40);
  EXPECT_EQ(a.height, 24);
}

TEST(CoordinateSynthesis, CoordinatesLieInTheSample) {
  for (bool periodic : {true, false}) {
    const CoordinateMap m = synthesizeCoordinates(defaultFeatures(), surface(37, 53, 3, periodic));
    ASSERT_EQ(m.xy.size(), std::size_t(37 * 53 * 2));
    EXPECT_EQ(m.sampleWidth, 16);
    for (int y = 0; y < m.height; ++y)
      for (int x = 0; x < m.width; ++x) {
        EXPECT_LT(m.x(x, y), 16);
        EXPECT_LT(m.y(x, y), 16);
      }
  }
}

TEST(CoordinateSynthesis, APeriodicMapTilesWithoutASeam) {
  // Across the wrap (last column -> first) a periodic map matches like its interior;
  // averaged over seeds, so one lucky or unlucky column does not decide.
  double wrapPeriodic = 0.0, interior = 0.0, wrapOpen = 0.0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const CoordinateMap p = synthesizeCoordinates(defaultFeatures(), surface(64, 64, seed, true));
    const CoordinateMap o = synthesizeCoordinates(defaultFeatures(), surface(64, 64, seed, false));
    wrapPeriodic += seamError(p, defaultFeatures(), 63, 0);
    wrapOpen += seamError(o, defaultFeatures(), 63, 0);
    for (int x = 0; x < 63; ++x) interior += seamError(p, defaultFeatures(), x, x + 1) / 63.0;
  }
  EXPECT_LT(wrapPeriodic, 2.0 * interior) << "interior " << interior;
  EXPECT_GT(wrapOpen, wrapPeriodic);
}

TEST(CoordinateSynthesis, RepeatsLessThanTiling) {
  const FeatureImage& f = defaultFeatures();
  const CoordinateMap tiled = tiledCoordinates(16, 16, 64, 64);
  const double tiling = periodAutocorrelation(throughMap(tiled, f), 64, 64, 16, 16);
  EXPECT_NEAR(tiling, 1.0, 1e-9);
  const CoordinateMap s = synthesizeCoordinates(f, surface(64, 64, 1));
  const double synthesized = periodAutocorrelation(throughMap(s, f), 64, 64, 16, 16);
  EXPECT_LT(synthesized, 0.5);
}

// Histogram preservation: every sample texel is shown about as often as a uniform
// use would (16 times on a 4 x 4-sample surface), more evenly than without the
// histogram weight, and the surface keeps every feature's mean and variance within
// 5 % (the acceptance of docs/BENCHMARKS.md "Texture synthesis"), for three seeds.
TEST(CoordinateSynthesis, KeepsTheSamplesHistogram) {
  const FeatureImage& f = defaultFeatures();
  // RMS over sample texels of uses / expected uses - 1.
  const auto spread = [&f](const CoordinateMap& m) {
    std::vector<double> uses(std::size_t(f.width) * f.height, 0.0);
    for (int y = 0; y < m.height; ++y)
      for (int x = 0; x < m.width; ++x) uses[std::size_t(m.y(x, y)) * f.width + m.x(x, y)] += 1.0;
    const double expected = double(m.width) * m.height / double(uses.size());
    double sum = 0.0;
    for (double u : uses) sum += (u / expected - 1.0) * (u / expected - 1.0);
    return std::sqrt(sum / double(uses.size()));
  };
  // The largest relative change of a feature's mean (against its spread: the
  // features are centred) and variance over the surface, against the sample's.
  const auto worstChange = [&f](const CoordinateMap& m) {
    double worst = 0.0;
    for (int c = 0; c < f.dims; ++c) {
      double sm = 0, sv = 0, mm = 0, mv = 0;
      const int n = f.width * f.height, nm = m.width * m.height;
      for (int t = 0; t < n; ++t) sm += f.values[std::size_t(t) * f.dims + c] / n;
      for (int t = 0; t < n; ++t) sv += std::pow(f.values[std::size_t(t) * f.dims + c] - sm, 2) / n;
      for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x) mm += f.at(m.x(x, y), m.y(x, y))[c] / nm;
      for (int y = 0; y < m.height; ++y)
        for (int x = 0; x < m.width; ++x)
          mv += std::pow(f.at(m.x(x, y), m.y(x, y))[c] - mm, 2) / nm;
      worst = std::max({worst, std::abs(mm - sm) / std::sqrt(sv), std::abs(mv - sv) / sv});
    }
    return worst;
  };
  for (std::uint64_t seed : {1, 2, 3}) {
    SCOPED_TRACE(seed);
    const CoordinateMap with = synthesizeCoordinates(f, surface(64, 64, seed));
    SynthesisSettings none = surface(64, 64, seed);
    none.histogram = 0.0;
    const CoordinateMap without = synthesizeCoordinates(f, none);
    // Measured: 0.087, 0.075, 0.075 against 0.180, 0.119, 0.103 without.
    EXPECT_LT(spread(with), 0.1);
    EXPECT_LT(spread(with), spread(without));
    EXPECT_LT(worstChange(with), 0.05);
  }
}

// The live histogram counts are taken in a fixed order: one thread or many, the
// same map.
TEST(CoordinateSynthesis, IsTheSameOnOneThread) {
  const CoordinateMap many = synthesizeCoordinates(defaultFeatures(), surface(48, 40, 5));
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  EXPECT_EQ(synthesizeCoordinates(defaultFeatures(), surface(48, 40, 5)).xy, many.xy);
}

TEST(CoordinateSynthesis, MipsPointIntoTheSampleMips) {
  const CoordinateMap s = synthesizeCoordinates(defaultFeatures(), surface(64, 48, 2));
  const std::vector<CoordinateMap> mips = coordinateMips(s, 5);
  ASSERT_EQ(mips.size(), 5u);
  for (int m = 0; m < 5; ++m) {
    EXPECT_EQ(mips[m].width, 64 >> m);
    EXPECT_EQ(mips[m].height, 48 >> m);
    EXPECT_EQ(mips[m].sampleWidth, 16 >> m);
    for (int y = 0; y < mips[m].height; ++y)
      for (int x = 0; x < mips[m].width; ++x) {
        EXPECT_EQ(mips[m].x(x, y), s.x(x << m, y << m) >> m);
        EXPECT_LT(mips[m].y(x, y), std::max(1, 16 >> m));
      }
  }
}

TEST(CoordinateSynthesis, RefusesBadSettings) {
  EXPECT_THROW(synthesizeCoordinates(defaultFeatures(), surface(0, 5)), InputError);
  EXPECT_THROW(synthesizeCoordinates(defaultFeatures(), surface(5, 20000)), InputError);
  EXPECT_THROW(synthesizeCoordinates(FeatureImage{}, surface(5, 5)), InputError);
  SynthesisSettings bad = surface(8, 8);
  bad.jitter = 2.0;
  EXPECT_THROW(synthesizeCoordinates(defaultFeatures(), bad), InputError);
}

TEST(CoordinateSynthesis, FeaturesFromParametersSeparateDifferentTexels) {
  // Two texels with one lobe each, bright and dark: the first component tells them apart.
  const ParameterLayout L{1, 1};
  std::vector<double> params(std::size_t(2 * L.size()), 0.0);
  for (int t = 0; t < 2; ++t) {
    double* x = params.data() + t * L.size();
    for (int c = 0; c < 3; ++c) x[L.mu(0, c)] = t == 0 ? 1.0 : 0.1;
    x[L.xi(0, 0) + 2] = 1.0;
    x[L.lambda(0, 0)] = 4.0;
    x[L.alpha(0, 0)] = x[L.alpha(0, 1)] = 1.0;
  }
  const FeatureImage f = appearanceFeatures(L, 2, 1, params.data(), 4);
  EXPECT_EQ(f.dims, 4);
  EXPECT_GT(std::abs(f.at(0, 0)[0] - f.at(1, 0)[0]), 0.1f);
}

}  // namespace
}  // namespace lobe::synth
