// The Bonn UBO2014 `.btf` reader (and the writer the tests use): round trips
// against the exact product of the stored factors, every colour model against
// a forward transform computed here, the FMF and BDI layouts, the read
// options, and a clear InputError, never a crash, for damaged input.

#include <Imath/half.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "TempDir.h"
#include "lobe/btf/Btf.h"
#include "lobe/io/BtfSource.h"
#include "lobe/io/Ubo2014Writer.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"

namespace {

namespace fs = std::filesystem;
using lobe::Btf;
using lobe::Direction;
using lobe::Sampling;
using lobe::io::BtfSource;
using lobe::io::ReadOptions;
using lobe::io::Ubo2014Factor;
using lobe::io::Ubo2014WriteOptions;

constexpr double kEps = 1e-5;  // the format's log offset (docs/FORMATS.md 7)

using Ubo2014 = lobe::testing::TempDirTest<>;

// 4 lights x 3 views = 12 pairs.
Sampling smallSampling() {
  return Sampling({Direction::fromDegrees(0, 0), Direction::fromDegrees(30, 45),
                   Direction::fromDegrees(60, 200), Direction::fromDegrees(75, 337.5)},
                  {Direction::fromDegrees(0, 0), Direction::fromDegrees(45, 90),
                   Direction::fromDegrees(60, 270)});
}

// 2 x 2 pairs, for the byte-by-byte truncation loops.
Sampling tinySampling() {
  return Sampling({Direction::fromDegrees(10, 0), Direction::fromDegrees(50, 120)},
                  {Direction::fromDegrees(0, 0), Direction::fromDegrees(40, 300)});
}

// UBO2014 "Dome 1" (docs/FORMATS.md 10): 151 directions.
std::vector<Direction> dome1() {
  const double theta[] = {0, 11, 23.5, 30, 37.5, 45, 52.5, 60, 67.5, 75};
  const int count[] = {1, 6, 12, 12, 12, 18, 18, 24, 24, 24};
  const double offset[] = {0, 15, 0, 15, 0, 0, 7.5, 0, 7.5, 0};
  std::vector<Direction> dirs;
  for (int r = 0; r < 10; ++r)
    for (int a = 0; a < count[r]; ++a)
      dirs.push_back(Direction::fromDegrees(theta[r], offset[r] + 360.0 * a / count[r]));
  return dirs;
}

std::vector<float> readAll(const BtfSource& s) {
  std::vector<float> out(std::size_t(s.texelCount()) * std::size_t(s.pairCount()) * 3);
  s.readTexelRows(0, s.height(), out.data());
  return out;
}

float at(const std::vector<float>& all, const BtfSource& s, int t, int k, int c) {
  return all[(std::size_t(t) * std::size_t(s.pairCount()) + std::size_t(k)) * 3 + std::size_t(c)];
}

std::vector<std::uint8_t> fileBytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::unique_ptr<BtfSource> openBytes(const std::vector<std::uint8_t>& b,
                                     const ReadOptions& o = {}) {
  return lobe::io::openUbo2014Bytes(b.data(), b.size(), "bad.btf", o);
}

void putU32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + std::size_t(i)] = std::uint8_t(v >> (8 * i));
}

std::uint32_t getU32(const std::vector<std::uint8_t>& b, std::size_t at) {
  return std::uint32_t(b[at]) | std::uint32_t(b[at + 1]) << 8 | std::uint32_t(b[at + 2]) << 16 |
         std::uint32_t(b[at + 3]) << 24;
}

// Expects an InputError whose message names the file and contains `part`.
template <class F>
void expectInputError(F&& f, const std::string& file, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one containing \"" << part << "\"";
  } catch (const lobe::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(file), std::string::npos) << m;
    EXPECT_NE(m.find(part), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

// Where the fields of a DFMF file written by writeUbo2014Dfmf* lie, computed
// from the format description (docs/FORMATS.md 1-6) and the meta size in the file.
struct DfmfOffsets {
  std::size_t metaSize, sampling, width, rotations, model, scalar0, k0, rows0, cols0, u0;
};
DfmfOffsets dfmfOffsets(const std::vector<std::uint8_t>& b, int nL, int nV, int k0) {
  DfmfOffsets o{};
  o.metaSize = 10;
  o.sampling = 10 + getU32(b, 10);
  o.width = o.sampling + 4 + std::size_t(nV) * (12 + 8 * std::size_t(nL));
  o.rotations = o.width + 8;
  const std::size_t payload = o.rotations + 4 + 36 * getU32(b, o.rotations);
  o.model = payload + 4;
  o.scalar0 = payload + 4 + 4 + 12 + 36;
  o.k0 = o.scalar0 + 1;
  o.rows0 = o.k0 + 4;
  o.cols0 = o.rows0 + 4;
  o.u0 = o.cols0 + 4 + std::size_t(k0) * std::size_t(b[o.scalar0]);
  return o;
}

// Random factors for one matrix (values in [-1, 1]).
Ubo2014Factor randomFactor(std::size_t rows, std::size_t cols, int k, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Ubo2014Factor f;
  f.k = k;
  f.U.resize(rows * std::size_t(k));
  f.SxV.resize(cols * std::size_t(k));
  for (float& v : f.U) v = u(rng);
  for (float& v : f.SxV) v = u(rng);
  return f;
}

// sum_j U[row][j] SxV[col][j] of the values as stored, in double.
double product(const Ubo2014Factor& f, std::size_t row, std::size_t col, int scalarSize) {
  double sum = 0.0;
  for (int j = 0; j < f.k; ++j)
    sum +=
        double(lobe::io::roundToScalar(f.U[row * std::size_t(f.k) + std::size_t(j)], scalarSize)) *
        double(lobe::io::roundToScalar(f.SxV[col * std::size_t(f.k) + std::size_t(j)], scalarSize));
  return sum;
}

// A small DFMF file of random factors in colour model 0 (RGB).
std::string writeRandomDfmf(const std::string& p, int w, int h, const Sampling& s,
                            const Ubo2014WriteOptions& o = {}, int k = 2) {
  std::array<Ubo2014Factor, 3> ch;
  for (int c = 0; c < 3; ++c)
    ch[std::size_t(c)] =
        randomFactor(std::size_t(s.pairCount()), std::size_t(w * h), k, 10 + std::uint64_t(c));
  lobe::io::writeUbo2014DfmfFactors(p, w, h, s, ch, 0, o);
  return p;
}

// ---- Round trips ----

TEST_F(Ubo2014, DfmfRoundTripMatchesStoredFactorsAndGenerator) {
  const Btf btf = lobe::synth::generate({"default", 8, 6, 7}, smallSampling());
  double norm = 0.0, largest = 0.0;
  for (float v : btf.data()) {
    norm += double(v) * v;
    largest = std::max(largest, double(std::abs(v)));
  }
  // The best rank-r error (Eckart-Young), from a full SVD of each YUV
  // channel's K x W H matrix, mapped back to RGB.
  Eigen::Matrix3d yuvToRgb;
  yuvToRgb << 1, 0, 1.13983, 1, -0.39465, -0.5806, 1, 2.03211, 0;
  const Eigen::Matrix3d toYuv = yuvToRgb.inverse();
  std::array<Eigen::MatrixXd, 3> yuv;
  for (auto& m : yuv) m.resize(12, 48);
  for (int t = 0; t < 48; ++t)
    for (int k = 0; k < 12; ++k) {
      const Eigen::Vector3d v =
          toYuv * Eigen::Vector3d(btf.at(t, k, 0), btf.at(t, k, 1), btf.at(t, k, 2));
      for (int c = 0; c < 3; ++c) yuv[std::size_t(c)](k, t) = v[c];
    }
  auto bestError = [&](int r) {
    std::array<Eigen::MatrixXd, 3> approx;
    for (int c = 0; c < 3; ++c) {
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(yuv[std::size_t(c)],
                                            Eigen::ComputeThinU | Eigen::ComputeThinV);
      approx[std::size_t(c)] = svd.matrixU().leftCols(r) *
                               svd.singularValues().head(r).asDiagonal() *
                               svd.matrixV().leftCols(r).transpose();
    }
    double e = 0.0;
    for (int t = 0; t < 48; ++t)
      for (int k = 0; k < 12; ++k) {
        const Eigen::Vector3d v(approx[0](k, t), approx[1](k, t), approx[2](k, t));
        const Eigen::Vector3d rgb = yuvToRgb * v;
        for (int c = 0; c < 3; ++c) e += (rgb[c] - btf.at(t, k, c)) * (rgb[c] - btf.at(t, k, c));
      }
    return std::sqrt(e / norm);
  };
  // Full rank (12 = K) loses only half rounding (relative 2^-11 per factor);
  // rank 4 must come within 1 % of the best rank-4 error plus that rounding.
  // RecordProperty reports the measured errors.
  for (const int components : {12, 4}) {
    SCOPED_TRACE(components);
    const double best = bestError(components);
    const double bound = 1.01 * best + 2e-3;
    const std::string p = path("rt" + std::to_string(components) + ".btf");
    const lobe::io::Ubo2014Dfmf stored = lobe::io::writeUbo2014Dfmf(p, btf, components);
    EXPECT_EQ(stored.scalarSize, 2);
    EXPECT_FALSE(fs::exists(p + ".tmp"));
    auto src = lobe::io::openUbo2014(p);
    EXPECT_EQ(src->format(), "ubo2014-dfmf");
    EXPECT_EQ(src->path(), p);
    EXPECT_FALSE(src->pairMajor());
    EXPECT_TRUE(src->warnings().empty());
    ASSERT_EQ(src->width(), 8);
    ASSERT_EQ(src->height(), 6);
    ASSERT_EQ(src->sampling().lightCount(), 4);
    ASSERT_EQ(src->sampling().viewCount(), 3);
    for (int k = 0; k < 12; ++k) {
      EXPECT_NEAR(src->sampling().light(k).thetaDeg, btf.sampling().light(k).thetaDeg, 1e-4);
      EXPECT_NEAR(src->sampling().view(k).phiDeg, btf.sampling().view(k).phiDeg, 1e-4);
    }
    const std::vector<float> all = readAll(*src);
    double err = 0.0;
    for (int t = 0; t < 48; ++t)
      for (int k = 0; k < 12; ++k) {
        const std::array<float, 3> want = stored.rgb(t, k);
        for (int c = 0; c < 3; ++c) {
          // Float precision: the reader's blocked products sum in another order.
          ASSERT_NEAR(at(all, *src, t, k, c), want[std::size_t(c)], 1e-6 * largest + 1e-6)
              << "texel " << t << " pair " << k << " channel " << c;
          const double d = double(at(all, *src, t, k, c)) - btf.at(t, k, c);
          err += d * d;
        }
      }
    const double relative = std::sqrt(err / norm);
    RecordProperty("relative_error_rank_" + std::to_string(components), std::to_string(relative));
    RecordProperty("best_error_rank_" + std::to_string(components), std::to_string(best));
    EXPECT_LT(relative, bound);
  }
}

TEST_F(Ubo2014, BandsPairsAndThreadsAgree) {
  const Btf btf = lobe::synth::generate({"default", 8, 6, 3}, smallSampling());
  const std::string p = path("a.btf");
  lobe::io::writeUbo2014Dfmf(p, btf, 5);
  auto src = lobe::io::openUbo2014(p);
  const std::vector<float> all = readAll(*src);
  const std::size_t stride = 12 * 3;
  std::vector<float> band(3 * 8 * stride);
  src->readTexelRows(2, 3, band.data());
  for (std::size_t i = 0; i < band.size(); ++i) ASSERT_EQ(band[i], all[2 * 8 * stride + i]) << i;
  std::vector<float> pair(48 * 3);
  for (int k = 0; k < 12; ++k) {
    src->readPair(k, pair.data());
    for (int t = 0; t < 48; ++t)
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(pair[std::size_t(t) * 3 + std::size_t(c)], at(all, *src, t, k, c), 1e-5f);
  }
  // Several threads at once see the same values (no shared scratch).
  std::vector<std::vector<float>> results(4, std::vector<float>(all.size()));
  std::vector<std::thread> threads;
  for (auto& r : results)
    threads.emplace_back([&src, &r] {
      for (int rep = 0; rep < 20; ++rep) src->readTexelRows(0, 6, r.data());
    });
  for (auto& t : threads) t.join();
  for (const auto& r : results) EXPECT_EQ(r, all);
}

TEST_F(Ubo2014, FlipRowsReversesImageRows) {
  const Btf btf = lobe::synth::generate({"default", 8, 6, 5}, smallSampling());
  const std::string p = path("f.btf");
  lobe::io::writeUbo2014Dfmf(p, btf, 6);
  auto plain = lobe::io::openUbo2014(p);
  ReadOptions flip;
  flip.flipRows = true;
  auto flipped = lobe::io::openUbo2014(p, flip);
  EXPECT_NE(plain->signature(), flipped->signature());
  const std::vector<float> a = readAll(*plain), b = readAll(*flipped);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x)
      for (int k = 0; k < 12; ++k)
        for (int c = 0; c < 3; ++c)
          ASSERT_EQ(at(b, *flipped, y * 8 + x, k, c), at(a, *plain, (5 - y) * 8 + x, k, c));
  std::vector<float> pa(48 * 3), pb(48 * 3);
  plain->readPair(7, pa.data());
  flipped->readPair(7, pb.data());
  for (int y = 0; y < 6; ++y)
    for (int i = 0; i < 8 * 3; ++i)
      EXPECT_EQ(pb[std::size_t(y * 24 + i)], pa[std::size_t((5 - y) * 24 + i)]);
  // A band of a flipped source is the matching rows of its full read.
  std::vector<float> band(2 * 8 * 36);
  flipped->readTexelRows(1, 2, band.data());
  for (std::size_t i = 0; i < band.size(); ++i) ASSERT_EQ(band[i], b[8 * 36 + i]);
}

TEST_F(Ubo2014, StreamsAFullSizeDome1File) {
  // 400 x 400 texels, 151 x 151 directions: SxV is generated while writing.
  const Sampling dome(dome1(), dome1());
  ASSERT_EQ(dome.pairCount(), 22801);
  const int W = 400, H = 400, k = 2;
  auto sxvValue = [](std::size_t row, int j) {
    return float((row % 997) + 1) * (j == 0 ? 1e-3f : -2e-4f);
  };
  std::array<Ubo2014Factor, 3> ch;
  for (int c = 0; c < 3; ++c) {
    Ubo2014Factor& f = ch[std::size_t(c)];
    f.k = k;
    f.U.resize(22801 * k);
    for (std::size_t i = 0; i < f.U.size(); ++i) f.U[i] = float(i % 13) * 0.0625f + float(c);
    f.sxvRows = [&](std::size_t row0, std::size_t count, float* out) {
      for (std::size_t r = 0; r < count; ++r)
        for (int j = 0; j < k; ++j) out[r * k + std::size_t(j)] = sxvValue(row0 + r, j);
    };
  }
  const std::string p = path("dome.btf");
  lobe::io::writeUbo2014DfmfFactors(p, W, H, dome, ch, 0);
  EXPECT_EQ(fs::file_size(p), 10 + 299 + 4 + 151 * (12 + 8 * 151) + 8 + 4 + 4 + 4 + 12 + 36 +
                                  3 * (13 + 2 * k + 2 * k * (22801 + 160000)));
  auto src = lobe::io::openUbo2014(p);
  ASSERT_EQ(src->pairCount(), 22801);
  std::vector<float> rgb(std::size_t(W) * H * 3);
  for (int pairIndex : {0, 12345, 22800}) {
    src->readPair(pairIndex, rgb.data());
    for (std::size_t t : {std::size_t(0), std::size_t(401), std::size_t(159999)})
      for (int c = 0; c < 3; ++c) {
        double want = 0.0;
        for (int j = 0; j < k; ++j)
          want += double(lobe::io::roundToScalar(
                      ch[std::size_t(c)].U[std::size_t(pairIndex * k + j)], 2)) *
                  double(lobe::io::roundToScalar(sxvValue(t, j), 2));
        EXPECT_NEAR(rgb[t * 3 + std::size_t(c)], want, 1e-5 * std::abs(want) + 1e-6);
      }
  }
}

// ---- Scalar sizes, colour models, cosine ----

TEST_F(Ubo2014, HalfFloatAndDoubleFactors) {
  const Sampling s = smallSampling();
  for (int scalarSize : {2, 4, 8}) {
    SCOPED_TRACE(scalarSize);
    std::array<Ubo2014Factor, 3> ch;
    for (int c = 0; c < 3; ++c)
      ch[std::size_t(c)] = randomFactor(12, 20, 3, 100 + std::uint64_t(c));
    Ubo2014WriteOptions o;
    o.scalarSize = scalarSize;
    const std::string p = path("s" + std::to_string(scalarSize) + ".btf");
    lobe::io::writeUbo2014DfmfFactors(p, 5, 4, s, ch, 0, o);
    auto src = lobe::io::openUbo2014(p);
    const std::vector<float> all = readAll(*src);
    for (int t = 0; t < 20; ++t)
      for (int k = 0; k < 12; ++k)
        for (int c = 0; c < 3; ++c)
          ASSERT_NEAR(at(all, *src, t, k, c),
                      product(ch[std::size_t(c)], std::size_t(k), std::size_t(t), scalarSize),
                      1e-6);
    // Half rounding is visible: a half file differs from the float products.
    if (scalarSize == 2) {
      double diff = 0.0;
      for (int t = 0; t < 20; ++t)
        diff += std::abs(at(all, *src, t, 0, 0) - product(ch[0], 0, std::size_t(t), 4));
      EXPECT_GT(diff, 1e-5);
    }
  }
}

// Forward transforms written here, independently of the reader's inverses.
Eigen::Vector3d forward(int model, const Eigen::Vector3d& rgb, const Eigen::Matrix3d& pcaM,
                        const Eigen::Vector3d& pcaMean) {
  Eigen::Matrix3d yuvToRgb;
  yuvToRgb << 1, 0, 1.13983, 1, -0.39465, -0.5806, 1, 2.03211, 0;
  const Eigen::Vector3d yuv = yuvToRgb.inverse() * rgb;
  switch (model) {
    case 0:
      return rgb;
    case 1:
      return yuv;
    case 2: {  // linear sRGB -> XYZ -> CIE L*a*b*, D65
      Eigen::Matrix3d toXyz;
      toXyz << 0.4124564, 0.3575761, 0.1804375, 0.2126729, 0.7151522, 0.0721750, 0.0193339,
          0.1191920, 0.9503041;
      const Eigen::Vector3d xyz = toXyz * rgb;
      const double d = 6.0 / 29.0;
      auto f = [d](double t) {
        return t > d * d * d ? std::cbrt(t) : t / (3 * d * d) + 4.0 / 29.0;
      };
      const double fx = f(xyz[0] / 0.95047), fy = f(xyz[1]), fz = f(xyz[2] / 1.08883);
      return {116 * fy - 16, 500 * (fx - fy), 200 * (fy - fz)};
    }
    case 3:  // rgb = v M + mean
      return ((rgb - pcaMean).transpose() * pcaM.inverse()).transpose();
    case 4:
      return {rgb[0] / 4 + rgb[1] / 2 + rgb[2] / 4, (rgb[0] - rgb[2]) / 2,
              -rgb[0] / 4 + rgb[1] / 2 - rgb[2] / 4};
    case 9:
      return {std::log(yuv[0] + kEps), yuv[1], yuv[2]};
    case 10: {
      auto lg = [](double v) { return std::copysign(std::log(std::abs(v) / kEps), v); };
      return {std::log(yuv[0] + kEps), lg(yuv[1]), lg(yuv[2])};
    }
    case 11:
      return {std::log(yuv[0] + kEps), yuv[1] / (yuv[0] + kEps), yuv[2] / (yuv[0] + kEps)};
    case 12:
      return {std::log(rgb[0] + kEps), std::log(rgb[1] + kEps), std::log(rgb[2] + kEps)};
  }
  return rgb;
}

TEST_F(Ubo2014, EveryColourModelDecodes) {
  const Sampling s = smallSampling();
  const int W = 3, H = 2, T = 6, K = 12;
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0.02, 3.0);  // HDR: above 1 too
  std::vector<Eigen::Vector3d> targets;                 // texel-major, pair fastest
  while (int(targets.size()) < T * K) {
    const Eigen::Vector3d rgb(u(rng), u(rng), u(rng));
    const Eigen::Vector3d yuv = forward(1, rgb, {}, {});
    if (std::abs(yuv[1]) > 1e-3 && std::abs(yuv[2]) > 1e-3)
      targets.push_back(rgb);  // model 10 needs |U|, |V| >= eps
  }
  Eigen::Matrix3d pcaM;
  pcaM << 0.8, 0.1, -0.3, 0.2, 0.9, 0.1, -0.1, 0.3, 1.1;
  const Eigen::Vector3d pcaMean(0.05, -0.02, 0.1);
  for (int model : {0, 1, 2, 3, 4, 9, 10, 11, 12}) {
    SCOPED_TRACE(model);
    // U = identity (k = K), SxV row t = the coordinates of texel t: the stored
    // product is exactly the model's coordinates, in float.
    std::array<Ubo2014Factor, 3> ch;
    for (auto& f : ch) {
      f.k = K;
      f.U.assign(std::size_t(K * K), 0.0f);
      for (int k = 0; k < K; ++k) f.U[std::size_t(k * K + k)] = 1.0f;
      f.SxV.resize(std::size_t(T * K));
    }
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < K; ++k) {
        const Eigen::Vector3d v = forward(model, targets[std::size_t(t * K + k)], pcaM, pcaMean);
        for (int c = 0; c < 3; ++c) ch[std::size_t(c)].SxV[std::size_t(t * K + k)] = float(v[c]);
      }
    Ubo2014WriteOptions o;
    o.scalarSize = 4;
    for (int i = 0; i < 3; ++i) {
      o.colourMean[std::size_t(i)] = float(pcaMean[i]);
      for (int j = 0; j < 3; ++j) o.colourMatrix[std::size_t(3 * i + j)] = float(pcaM(i, j));
    }
    const std::string p = path("m" + std::to_string(model) + ".btf");
    lobe::io::writeUbo2014DfmfFactors(p, W, H, s, ch, model, o);
    auto src = lobe::io::openUbo2014(p);
    const std::vector<float> all = readAll(*src);
    for (int t = 0; t < T; ++t)
      for (int k = 0; k < K; ++k)
        for (int c = 0; c < 3; ++c) {
          const double want = targets[std::size_t(t * K + k)][c];
          ASSERT_NEAR(at(all, *src, t, k, c), want, 2e-4 * want + 1e-5)
              << "texel " << t << " pair " << k;
        }
  }
}

TEST_F(Ubo2014, UnknownColourModelIsRefused) {
  std::array<Ubo2014Factor, 3> ch;
  for (int c = 0; c < 3; ++c) ch[std::size_t(c)] = randomFactor(4, 2, 1, 1);
  for (int model : {5, 7, -1}) {
    const std::string p = path("u.btf");
    lobe::io::writeUbo2014DfmfFactors(p, 2, 1, tinySampling(), ch, model);
    expectInputError([&] { lobe::io::openUbo2014(p); }, p, "colour model " + std::to_string(model));
  }
}

TEST_F(Ubo2014, CosineFlagBothWays) {
  const Sampling s = smallSampling();
  for (bool flag : {true, false}) {
    Ubo2014WriteOptions o;
    o.cosineFlag = flag;
    o.scalarSize = 4;
    std::array<Ubo2014Factor, 3> ch;
    for (int c = 0; c < 3; ++c) ch[std::size_t(c)] = randomFactor(12, 6, 2, 40 + std::uint64_t(c));
    const std::string p = path(flag ? "c1.btf" : "c0.btf");
    lobe::io::writeUbo2014DfmfFactors(p, 3, 2, s, ch, 0, o);
    ReadOptions asStored;
    asStored.includeCosine = false;
    auto with = lobe::io::openUbo2014(p);
    auto without = lobe::io::openUbo2014(p, asStored);
    const std::vector<float> a = readAll(*with), b = readAll(*without);
    std::vector<float> pair(6 * 3);
    for (int t = 0; t < 6; ++t)
      for (int k = 0; k < 12; ++k) {
        const double cosL = std::cos(s.light(k).thetaDeg * std::numbers::pi / 180.0);
        for (int c = 0; c < 3; ++c) {
          const double stored = product(ch[std::size_t(c)], std::size_t(k), std::size_t(t), 4);
          EXPECT_NEAR(at(b, *without, t, k, c), stored, 1e-6);
          // A set flag means the values already hold the cosine.
          EXPECT_NEAR(at(a, *with, t, k, c), flag ? stored : stored * cosL, 1e-6);
        }
      }
    with->readPair(9, pair.data());
    const double cos9 = std::cos(s.light(9).thetaDeg * std::numbers::pi / 180.0);
    EXPECT_NEAR(pair[3], product(ch[0], 9, 1, 4) * (flag ? 1.0 : cos9), 1e-6);
  }
}

TEST_F(Ubo2014, MetaVersionsAndRotations) {
  const Sampling s = tinySampling();
  for (int version : {1, 2, 3, 4}) {
    SCOPED_TRACE(version);
    Ubo2014WriteOptions o;
    o.metaVersion = version;
    o.rotationCount = std::uint32_t(version - 1);
    o.scalarSize = 4;
    const std::string p = writeRandomDfmf(path("v.btf"), 3, 2, s, o);
    ReadOptions asStored;
    asStored.includeCosine = false;
    auto src = lobe::io::openUbo2014(p);
    auto raw = lobe::io::openUbo2014(p, asStored);
    const std::vector<float> a = readAll(*src), b = readAll(*raw);
    // Version 1 has no cosine flag: the values lack the cosine and get it.
    const double cosL = std::cos(50 * std::numbers::pi / 180.0);
    EXPECT_NEAR(at(a, *src, 1, 1, 0),
                version == 1 ? at(b, *raw, 1, 1, 0) * cosL : at(b, *raw, 1, 1, 0), 1e-6);
  }
}

// ---- FMF and BDI ----

TEST_F(Ubo2014, Fmf12AndFmf06) {
  const Sampling s = smallSampling();
  const Ubo2014Factor f = randomFactor(36, 20, 4, 77);
  struct Case {
    Ubo2014WriteOptions::Layout layout;
    bool rotations, log, heightMap;
    const char* format;
  };
  for (const Case& cs :
       {Case{Ubo2014WriteOptions::Layout::Fmf12, true, true, true, "ubo2014-fmf12"},
        Case{Ubo2014WriteOptions::Layout::Fmf12, true, false, false, "ubo2014-fmf12"},
        Case{Ubo2014WriteOptions::Layout::Fmf06, true, false, false, "ubo2014-fmf06"},
        Case{Ubo2014WriteOptions::Layout::Fmf06, false, false, false, "ubo2014-fmf06"}}) {
    Ubo2014WriteOptions o;
    o.layout = cs.layout;
    o.rotationBlock = cs.rotations;
    o.rotationCount = cs.rotations ? 2 : 0;
    o.dynamicRangeMethod = cs.log ? 1 : 0;
    o.heightMap = cs.heightMap;
    o.scalarSize = 4;
    const std::string p = path("fmf.btf");
    lobe::io::writeUbo2014FmfFactors(p, 5, 4, s, f, o);
    const std::vector<std::uint8_t> b = fileBytes(p);
    EXPECT_EQ(
        std::string(
            b.begin(),
            b.begin() + (cs.rotations || cs.layout == Ubo2014WriteOptions::Layout::Fmf12 ? 9 : 8)),
        cs.layout == Ubo2014WriteOptions::Layout::Fmf12
            ? "!FMF12FCE"
            : (cs.rotations ? "!FMF06FCR" : "!FMF06FC"));
    auto src = lobe::io::openUbo2014(p);
    EXPECT_EQ(src->format(), cs.format);
    const std::vector<float> all = readAll(*src);
    for (int t = 0; t < 20; ++t)
      for (int k = 0; k < 12; ++k)
        for (int c = 0; c < 3; ++c) {
          const double v =
              product(f, std::size_t(k * 3 + c), std::size_t(t), 4);  // channel fastest
          const double want = cs.log ? std::exp(v) - kEps : v;
          ASSERT_NEAR(at(all, *src, t, k, c), want, 1e-5 * std::abs(want) + 1e-6);
        }
    std::vector<float> pair(20 * 3);
    src->readPair(5, pair.data());
    for (int t = 0; t < 20; ++t)
      EXPECT_NEAR(pair[std::size_t(t) * 3 + 2], at(all, *src, t, 5, 2), 1e-5);
  }
}

TEST_F(Ubo2014, BdiFullAndSparse) {
  const Btf btf = lobe::synth::generate({"default", 8, 6, 11}, smallSampling());
  // 4 scan lines per chunk over 6 rows: the last chunk is shorter.
  for (int scanLines : {4, 2, 100}) {
    SCOPED_TRACE(scanLines);
    const std::string p = path("b.btf");
    lobe::io::Ubo2014BdiOptions o;
    o.scanLinesPerChunk = scanLines;
    lobe::io::writeUbo2014Bdi(p, btf, o);
    auto src = lobe::io::openUbo2014(p);
    EXPECT_EQ(src->format(), "ubo2014-bdi");
    EXPECT_TRUE(src->warnings().empty());
    const std::vector<float> all = readAll(*src);
    for (int t = 0; t < 48; ++t)
      for (int k = 0; k < 12; ++k)
        for (int c = 0; c < 3; ++c)
          ASSERT_EQ(at(all, *src, t, k, c), float(Imath::half(btf.at(t, k, c))));
    std::vector<float> pair(48 * 3);
    src->readPair(10, pair.data());
    for (int t = 0; t < 48; ++t) EXPECT_EQ(pair[std::size_t(t) * 3 + 1], at(all, *src, t, 10, 1));
  }
  // Sparse: masked-out texels are not stored and read as zero.
  lobe::io::Ubo2014BdiOptions o;
  o.scanLinesPerChunk = 1;
  o.mask.assign(48, 1);
  for (int t : {0, 5, 17, 40, 47}) o.mask[std::size_t(t)] = 0;
  const std::string p = path("sparse.btf");
  lobe::io::writeUbo2014Bdi(p, btf, o);
  ReadOptions flip;
  flip.flipRows = true;
  auto src = lobe::io::openUbo2014(p, flip);
  EXPECT_EQ(src->warnings().size(), 1u);
  const std::vector<float> all = readAll(*src);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 8; ++x) {
      const int fileTexel = (5 - y) * 8 + x;
      for (int k = 0; k < 12; ++k)
        ASSERT_EQ(at(all, *src, y * 8 + x, k, 2), o.mask[std::size_t(fileTexel)]
                                                      ? float(Imath::half(btf.at(fileTexel, k, 2)))
                                                      : 0.0f);
    }
}

TEST_F(Ubo2014, BdiCosineFlagClear) {
  const Btf btf = lobe::synth::generate({"default", 4, 3, 2}, smallSampling());
  lobe::io::Ubo2014BdiOptions o;
  o.cosineFlag = false;
  const std::string p = path("bc.btf");
  lobe::io::writeUbo2014Bdi(p, btf, o);
  auto src = lobe::io::openUbo2014(p);
  const std::vector<float> all = readAll(*src);
  const double cosL = std::cos(60 * std::numbers::pi / 180.0);
  EXPECT_NEAR(at(all, *src, 3, 6, 0), float(Imath::half(btf.at(3, 6, 0))) * cosL, 1e-6);
}

// ---- Detection and signatures ----

TEST_F(Ubo2014, DetectionAndSignature) {
  const std::string p = writeRandomDfmf(path("d.btf"), 3, 2, tinySampling());
  EXPECT_TRUE(lobe::io::looksLikeUbo2014(p));
  { std::ofstream(path("other.bin")) << "LOBEBTF1 not a btf"; }
  EXPECT_FALSE(lobe::io::looksLikeUbo2014(path("other.bin")));
  EXPECT_FALSE(lobe::io::looksLikeUbo2014(path("missing.btf")));
  expectInputError([&] { lobe::io::openUbo2014(path("missing.btf")); }, path("missing.btf"),
                   "cannot open");

  const std::uint64_t s1 = lobe::io::openUbo2014(p)->signature();
  EXPECT_EQ(lobe::io::openUbo2014(p)->signature(), s1);
  ReadOptions noCos;
  noCos.includeCosine = false;
  EXPECT_NE(lobe::io::openUbo2014(p, noCos)->signature(), s1);
  // Rewriting the file changes its modification time and so the signature.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  writeRandomDfmf(p, 3, 2, tinySampling());
  EXPECT_NE(lobe::io::openUbo2014(p)->signature(), s1);

  const std::vector<std::uint8_t> b = fileBytes(p);
  auto m1 = lobe::io::openUbo2014Bytes(b.data(), b.size(), "one");
  auto m2 = lobe::io::openUbo2014Bytes(b.data(), b.size(), "two");
  EXPECT_NE(m1->signature(), m2->signature());
  EXPECT_EQ(m1->path(), "one");
  EXPECT_EQ(readAll(*m1), readAll(*lobe::io::openUbo2014(p)));
}

// ---- Damaged input ----

TEST_F(Ubo2014, TruncatedAtEveryByteThrows) {
  const Sampling s = tinySampling();
  std::vector<std::string> files;
  Ubo2014WriteOptions o;
  files.push_back(writeRandomDfmf(path("t-dfmf.btf"), 3, 2, s, o));
  o.metaVersion = 4;
  o.rotationCount = 1;
  files.push_back(writeRandomDfmf(path("t-dfmf4.btf"), 3, 2, s, o));
  for (auto layout : {Ubo2014WriteOptions::Layout::Fmf12, Ubo2014WriteOptions::Layout::Fmf06}) {
    Ubo2014WriteOptions f;
    f.layout = layout;
    f.heightMap = true;
    f.dynamicRangeMethod = 1;
    f.rotationBlock = false;
    const std::string p =
        path(layout == Ubo2014WriteOptions::Layout::Fmf12 ? "t-fmf12.btf" : "t-fmf06.btf");
    lobe::io::writeUbo2014FmfFactors(p, 3, 2, s, randomFactor(12, 6, 2, 5), f);
    files.push_back(p);
  }
  const Btf btf = lobe::synth::generate({"default", 3, 2, 1}, s);
  lobe::io::Ubo2014BdiOptions bo;
  bo.scanLinesPerChunk = 1;
  lobe::io::writeUbo2014Bdi(path("t-bdi.btf"), btf, bo);
  files.push_back(path("t-bdi.btf"));
  bo.mask = {1, 0, 1, 1, 0, 1};
  lobe::io::writeUbo2014Bdi(path("t-sparse.btf"), btf, bo);
  files.push_back(path("t-sparse.btf"));

  for (const std::string& p : files) {
    SCOPED_TRACE(p);
    const std::vector<std::uint8_t> b = fileBytes(p);
    ASSERT_NO_THROW(openBytes(b));
    for (std::size_t n = 0; n < b.size(); ++n) {
      try {
        lobe::io::openUbo2014Bytes(b.data(), n, "trunc.btf");
        ADD_FAILURE() << "a prefix of " << n << " of " << b.size() << " bytes was accepted";
      } catch (const lobe::InputError& e) {
        ASSERT_EQ(std::string(e.what()).rfind("trunc.btf: ", 0), 0u) << e.what();
      }
    }
  }
}

TEST_F(Ubo2014, BadHeadersAreNamed) {
  const Sampling s = tinySampling();  // nL = nV = 2
  const std::vector<std::uint8_t> good = fileBytes(writeRandomDfmf(path("g.btf"), 3, 2, s));
  const DfmfOffsets o = dfmfOffsets(good, 2, 2, 2);
  ASSERT_EQ(getU32(good, o.rows0), 4u);
  ASSERT_EQ(getU32(good, o.cols0), 6u);
  ASSERT_NO_THROW(openBytes(good));
  auto patched = [&](std::size_t at, std::uint32_t v) {
    std::vector<std::uint8_t> b = good;
    putU32(b, at, v);
    return b;
  };
  auto bad = [&](const std::vector<std::uint8_t>& b, const std::string& part) {
    expectInputError([&] { openBytes(b); }, "bad.btf", part);
  };

  std::vector<std::uint8_t> b = good;
  b[1] = 'X';
  bad(b, "no known signature");
  b = good;
  std::memcpy(b.data(), "!PVF06FCR", 9);
  bad(b, "per-view factorised (PVF) files are not supported");
  std::memcpy(b.data(), "!PVF06FC", 8);
  bad(b, "(PVF) files are not supported");
  bad(patched(o.metaSize, getU32(good, 10) + 4), "meta block size");
  bad(patched(o.metaSize, 3), "meta block size");
  bad(patched(o.sampling, 0), "view count is 0");
  bad(patched(o.sampling, 0x7fffffff), "truncated");
  bad(patched(o.sampling + 12, 1000), "view 0 light directions");  // view 0's nL
  bad(patched(o.sampling + 40, 1), "view 1 has 1 lights but view 0 has 2");
  bad(patched(o.sampling + 52, 0x3f800000), "view 1 light 1");  // theta 1 rad, not 50 degrees
  bad(patched(o.width, 0), "width 0");
  bad(patched(o.width, 4), "channel 0 has 6 columns; expected W H = 8");
  bad(patched(o.rotations, 1000000), "rotation matrices");
  bad(patched(o.model, 6), "colour model 6");
  bad(patched(o.k0, 0), "channel 0 has 0 components");
  bad(patched(o.k0, 0xffffffff), "truncated");
  bad(patched(o.rows0, 5), "channel 0 has 5 rows; expected nL nV = 4");
  bad(patched(o.cols0, 7), "channel 0 has 7 columns; expected W H = 6");
  b = good;
  b[o.scalar0] = 3;
  bad(b, "scalar size 3");

  // A non-finite U is found when opening, a non-finite SxV when decoding.
  b = good;
  b[o.u0] = 0x00;
  b[o.u0 + 1] = 0x7c;  // half +inf
  bad(b, "U holds a non-finite value");
  b = good;
  const std::size_t sxv0 = o.u0 + 4 * 2 * 2;  // rows 4, k 2, half
  b[sxv0] = 0x01;
  b[sxv0 + 1] = 0x7e;  // half NaN
  auto src = openBytes(b);
  std::vector<float> out(6 * 4 * 3);
  expectInputError([&] { src->readTexelRows(0, 2, out.data()); }, "bad.btf",
                   "SxV holds a non-finite value");
  expectInputError([&] { src->readPair(0, out.data()); }, "bad.btf",
                   "SxV holds a non-finite value");

  // Extra bytes after the data are tolerated, with a warning.
  b = good;
  b.insert(b.end(), {1, 2, 3});
  EXPECT_EQ(openBytes(b)->warnings().size(), 1u);
}

TEST_F(Ubo2014, BadBdiIsNamed) {
  const Btf btf = lobe::synth::generate({"default", 3, 2, 1}, tinySampling());
  lobe::io::Ubo2014BdiOptions bo;
  bo.scanLinesPerChunk = 1;
  lobe::io::writeUbo2014Bdi(path("b.btf"), btf, bo);
  const std::vector<std::uint8_t> good = fileBytes(path("b.btf"));
  const DfmfOffsets o = dfmfOffsets(good, 2, 2, 0);
  const std::size_t lines = o.width + 8, compression = lines + 4, mask = compression + 1;
  const std::size_t chunk0 = mask + 6 + 4;  // mask, then 0 rotations
  ASSERT_EQ(getU32(good, chunk0), 3u * 4 * 3 * 2);
  std::vector<std::uint8_t> b = good;
  b[compression] = 1;
  expectInputError([&] { openBytes(b); }, "bad.btf", "bzip-compressed chunks are not supported");
  b[compression] = 7;
  expectInputError([&] { openBytes(b); }, "bad.btf", "unknown compression 7");
  b = good;
  putU32(b, lines, 0);
  expectInputError([&] { openBytes(b); }, "bad.btf", "0 scan lines");
  b = good;
  putU32(b, chunk0, 10);
  expectInputError([&] { openBytes(b); }, "bad.btf", "chunk 0 holds 10 bytes");
  b = good;
  b[chunk0 + 4 + 1] = 0x7c;  // half +inf in texel 0
  b[chunk0 + 4] = 0x00;
  auto src = openBytes(b);
  std::vector<float> out(6 * 4 * 3);
  expectInputError([&] { src->readTexelRows(0, 1, out.data()); }, "bad.btf",
                   "not finite at texel 0");
}

}  // namespace
