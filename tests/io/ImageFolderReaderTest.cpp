// The image-folder readers (UBO2003, UTIA, ATRIUM): names, round trips from
// the writers of io/FolderLayouts.h within each encoding's precision, and the
// errors and warnings for broken folders.

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "TempDir.h"
#include "lobe/btf/Btf.h"
#include "lobe/io/BtfSource.h"
#include "lobe/io/FolderLayouts.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"

namespace {

namespace fs = std::filesystem;
using lobe::Btf;
using lobe::Direction;
using lobe::InputError;
using lobe::Sampling;
using lobe::io::FolderLayout;
using lobe::io::ImageName;

using ImageFolderReader = lobe::testing::TempDirTest<>;

// 4 lights x 3 views, deliberately not in (theta, phi) order, with a light
// at phi 359.6 that the writer names pl000: the reader's order must come from
// the names.
Sampling smallSampling() {
  return Sampling({Direction::fromDegrees(60, 300), Direction::fromDegrees(0, 0),
                   Direction::fromDegrees(75, 359.6), Direction::fromDegrees(30, 45.4)},
                  {Direction::fromDegrees(45, 90), Direction::fromDegrees(0, 0),
                   Direction::fromDegrees(15, 120)});
}

// 6 x 4 texels: not square, so a transposed image fails.
Btf smallBtf(std::uint64_t seed = 7, float scale = 1.0f) {
  Btf b = lobe::synth::generate({"default", 6, 4, seed}, smallSampling());
  for (float& v : b.data()) v *= scale;
  return b;
}

struct Rounded {
  int theta, phi;
  bool operator==(const Rounded&) const = default;
};

Rounded rounded(const Direction& d) {
  int phi = int(std::lround(d.phiDeg)) % 360;
  if (phi < 0) phi += 360;
  return {int(std::lround(d.thetaDeg)), phi};
}

int findRounded(const std::vector<Direction>& dirs, const Direction& d) {
  for (int i = 0; i < int(dirs.size()); ++i)
    if (rounded(dirs[i]) == rounded(d)) return i;
  ADD_FAILURE() << "no direction rounds to theta " << d.thetaDeg << " phi " << d.phiDeg;
  return 0;
}

// The source's sampling is the written one with rounded angles, sorted by
// (theta, phi); returns, for each pair k of the source, the written pair.
std::vector<int> expectSamplingFromNames(const lobe::io::BtfSource& src, const Sampling& written) {
  const Sampling& s = src.sampling();
  EXPECT_EQ(s.lightCount(), written.lightCount());
  EXPECT_EQ(s.viewCount(), written.viewCount());
  const auto checkSorted = [](const std::vector<Direction>& dirs) {
    for (std::size_t i = 0; i < dirs.size(); ++i) {
      EXPECT_EQ(dirs[i].thetaDeg, std::round(dirs[i].thetaDeg));
      EXPECT_EQ(dirs[i].phiDeg, std::round(dirs[i].phiDeg));
      EXPECT_TRUE(dirs[i].w.isApprox(Direction::fromDegrees(dirs[i].thetaDeg, dirs[i].phiDeg).w));
      if (i > 0) {
        EXPECT_TRUE(std::pair(dirs[i - 1].thetaDeg, dirs[i - 1].phiDeg) <
                    std::pair(dirs[i].thetaDeg, dirs[i].phiDeg));
      }
    }
  };
  checkSorted(s.lights());
  checkSorted(s.views());
  std::vector<int> map(std::size_t(s.pairCount()));
  for (int k = 0; k < s.pairCount(); ++k)
    map[std::size_t(k)] = written.pairIndex(findRounded(written.lights(), s.light(k)),
                                            findRounded(written.views(), s.view(k)));
  return map;
}

std::vector<float> readPair(const lobe::io::BtfSource& src, int k) {
  std::vector<float> rgb(std::size_t(src.texelCount()) * 3);
  src.readPair(k, rgb.data());
  return rgb;
}

// The value an 8-bit sRGB writer stores and an exact reader returns.
float srgbQuantised(float linear) {
  const long code = std::lround(255.0f * lobe::io::linearToSrgb(linear));
  return lobe::io::srgbToLinear(float(code) / 255.0f);
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return {};
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::vector<fs::path> filesUnder(const fs::path& dir) {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

void writeBytes(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary) << bytes;
}

// ---- Names ----

TEST(ImageName, AcceptsTheDocumentedExamples) {
  ImageName n;
  ASSERT_TRUE(lobe::io::parseImageName("00008 tl000 pl000 tv030 pv030.jpg", n));
  EXPECT_EQ(n.style, ImageName::Style::Bonn);
  EXPECT_EQ(n.index, 8);
  EXPECT_EQ(n.thetaL, 0);
  EXPECT_EQ(n.phiL, 0);
  EXPECT_EQ(n.thetaV, 30);
  EXPECT_EQ(n.phiV, 30);
  EXPECT_EQ(n.extension, "jpg");

  ASSERT_TRUE(lobe::io::parseImageName("06560 tl075 pl345 tv075 pv330.HDR", n));
  EXPECT_EQ(n.index, 6560);
  EXPECT_EQ(n.thetaL, 75);
  EXPECT_EQ(n.phiL, 345);
  EXPECT_EQ(n.phiV, 330);
  EXPECT_EQ(n.extension, "hdr");

  ASSERT_TRUE(lobe::io::parseImageName("tl015_pl060_tv045_pv100.exr", n));
  EXPECT_EQ(n.style, ImageName::Style::Utia);
  EXPECT_EQ(n.index, -1);
  EXPECT_EQ(n.thetaL, 15);
  EXPECT_EQ(n.phiL, 60);
  EXPECT_EQ(n.thetaV, 45);
  EXPECT_EQ(n.phiV, 100);
  EXPECT_EQ(n.extension, "exr");
  ASSERT_TRUE(lobe::io::parseImageName("tl000_pl000_tv000_pv000.Png", n));
  EXPECT_EQ(n.extension, "png");

  int t = -1, p = -1;
  ASSERT_TRUE(lobe::io::parseViewFolderName("tv030_pv030", t, p));
  EXPECT_EQ(t, 30);
  EXPECT_EQ(p, 30);
  ASSERT_TRUE(lobe::io::parseViewFolderName("tv075_pv345", t, p));
  EXPECT_EQ(t, 75);
  EXPECT_EQ(p, 345);
}

TEST(ImageName, RejectsNearMisses) {
  using namespace std::string_literals;
  const std::vector<std::string> bad = {
      "",
      ".jpg",
      "00008 tl000 pl000 tv030.jpg",            // missing field
      "00008 tl000 pl000 tv030 pv30.jpg",       // 2-digit angle
      "00008 tl000 pl000 tv030 pv0300.jpg",     // 4-digit angle
      "0008 tl000 pl000 tv030 pv030.jpg",       // 4-digit prefix
      "000008 tl000 pl000 tv030 pv030.jpg",     // 6-digit prefix
      "00008_tl000_pl000_tv030_pv030.jpg",      // wrong separator
      "00008 tl000_pl000 tv030 pv030.jpg",      // mixed separators
      "00008  tl000 pl000 tv030 pv030.jpg",     // double space
      "00008 tl000 pl000 tv030 pv030",          // no extension
      "00008 tl000 pl000 tv030 pv030.",         // empty extension
      "00008 tl000 pl000 tv030 pv030.jpg~",     // trailing garbage
      "00008 tl000 pl000 tv030 pv030.jpg.bak",  // second extension
      "00008 tl000 pl000 tv030 pv030x.jpg",     // garbage before the dot
      "00008 tl000 pl000 tv030 pv030 .jpg",     // space before the dot
      " 00008 tl000 pl000 tv030 pv030.jpg",     // leading space
      "00008 tl000 pl000 pv030 tv030.jpg",      // fields swapped
      "00008 TL000 PL000 TV030 PV030.jpg",      // upper-case tags
      "00008 tl-01 pl000 tv030 pv030.jpg",      // sign
      "00008 tl000 pl000 tv030 pv030.jpg\0"s,   // embedded NUL
      "00008 tl000 pl0\0000 tv030 pv030.jpg"s,  // embedded NUL in a field
      "tl000_pl000_tv030_pv030",                // UTIA without extension
      "tl000 pl000 tv030 pv030.png",            // UTIA with spaces
      "00008_tl000_pl000_tv030_pv030.png",      // UTIA with a prefix
      "tl000_pl000_tv030_pv30.png",             // UTIA 2-digit angle
      "tl000_pl000_tv030_pv030_.png",           // UTIA trailing separator
      "tl000_pl000_tv030_pv030.png ",           // trailing space
      "Thumbs.db",
      "readme.txt",
      "tv030_pv030",
  };
  for (const std::string& name : bad) {
    ImageName n;
    n.thetaL = 123;
    EXPECT_FALSE(lobe::io::parseImageName(name, n)) << "accepted '" << name << "'";
    EXPECT_EQ(n.thetaL, 123) << "output written for a rejected name";
  }
  const std::vector<std::string> badFolders = {
      "",           "tv30_pv030",  "tv030-pv030", "tv030_pv030x", "tv030_pv030/",
      "tv030pv030", "pv030_tv030", "tl030_pl030", "TV030_PV030",  "tv030_pv03\0"s,
      "tv030_pv",
  };
  for (const std::string& name : badFolders) {
    int t = 7, p = 7;
    EXPECT_FALSE(lobe::io::parseViewFolderName(name, t, p)) << "accepted '" << name << "'";
    EXPECT_EQ(t, 7);
    EXPECT_EQ(p, 7);
  }
}

// Random mutations of valid names: never a crash, and a name that parses
// prints back to itself (so the parser accepts exactly the pattern).
TEST(ImageName, MutatedNamesParseOnlyIfTheyMatchThePattern) {
  const std::vector<std::string> seeds = {"00008 tl000 pl000 tv030 pv030.jpg",
                                          "tl015_pl060_tv045_pv100.exr"};
  const std::string alphabet = std::string("0123456789 _.tlpvTjgnexr\xff", 26) + '\0';
  std::mt19937 rng(12345);
  int parsed = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::string s = seeds[std::size_t(trial % 2)];
    const int edits = 1 + int(rng() % 3);
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = rng() % (s.size() + 1);
      const char c = alphabet[rng() % alphabet.size()];
      switch (rng() % 3) {
        case 0:
          if (pos < s.size()) s[pos] = c;
          break;
        case 1:
          s.insert(pos, 1, c);
          break;
        default:
          if (pos < s.size()) s.erase(pos, 1);
      }
    }
    ImageName n;
    if (!lobe::io::parseImageName(s, n)) continue;
    ++parsed;
    char buf[64];
    if (n.style == ImageName::Style::Bonn)
      std::snprintf(buf, sizeof buf, "%05d tl%03d pl%03d tv%03d pv%03d.", n.index, n.thetaL, n.phiL,
                    n.thetaV, n.phiV);
    else
      std::snprintf(buf, sizeof buf, "tl%03d_pl%03d_tv%03d_pv%03d.", n.thetaL, n.phiL, n.thetaV,
                    n.phiV);
    std::string lower = s;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    EXPECT_EQ(std::string(buf) + n.extension, lower.substr(0, std::strlen(buf)) + n.extension)
        << "'" << s << "'";
    EXPECT_EQ(s.size(), std::strlen(buf) + n.extension.size()) << "'" << s << "'";
  }
  EXPECT_GT(parsed, 100);  // the mutations do reach valid names
}

// ---- Round trips ----

TEST_F(ImageFolderReader, Ubo2003PngIsTheExactSrgbQuantisation) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "png");
  const auto src = lobe::io::openImageFolder(dir());
  EXPECT_EQ(src->format(), "ubo2003");
  EXPECT_EQ(src->path(), dir());
  EXPECT_TRUE(src->pairMajor());
  EXPECT_EQ(src->width(), 6);
  EXPECT_EQ(src->height(), 4);
  EXPECT_TRUE(src->warnings().empty());
  const std::vector<int> map = expectSamplingFromNames(*src, b.sampling());
  for (int k = 0; k < src->pairCount(); ++k) {
    const std::vector<float> rgb = readPair(*src, k);
    for (int t = 0; t < b.texelCount(); ++t)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(rgb[std::size_t(t) * 3 + c], srgbQuantised(b.at(t, map[k], c)))
            << "pair " << k << " texel " << t << " channel " << c;
  }
}

TEST_F(ImageFolderReader, UtiaPngIsTheExactSrgbQuantisationAndClipsAboveOne) {
  const Btf b = smallBtf(3, 20.0f);  // part of the values above 1 clip to white
  lobe::io::writeFolder(dir(), b, FolderLayout::Utia, "png");
  const auto src = lobe::io::openImageFolder(dir());
  EXPECT_EQ(src->format(), "utia");
  const std::vector<int> map = expectSamplingFromNames(*src, b.sampling());
  int clipped = 0;
  for (int k = 0; k < src->pairCount(); ++k) {
    const std::vector<float> rgb = readPair(*src, k);
    for (int t = 0; t < b.texelCount(); ++t)
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(rgb[std::size_t(t) * 3 + c], srgbQuantised(b.at(t, map[k], c)));
        clipped += b.at(t, map[k], c) > 1.0f;
      }
  }
  EXPECT_GT(clipped, 0);
}

// JPEG tolerance, stated: the reader returns exactly srgbToLinear of the
// decoded 8-bit codes; on smooth data (ramps of up to 3 codes per pixel)
// written at quality 95 the codes are within 1.5 codes on average and 8 at
// worst of the exact sRGB values (measured with libjpeg-turbo: 0.78 and 5.0;
// the 2x2 chroma subsampling dominates, so steeper ramps do worse: 1.3 and
// 9.8 at 9 codes per pixel).
TEST_F(ImageFolderReader, Ubo2003JpegDecodesTheCodesAndStaysCloseOnSmoothData) {
  const Sampling s = smallSampling();
  Btf b(16, 16, s);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int k = 0; k < b.pairCount(); ++k) {
        const float u = float(x) / 15, v = float(y) / 15, w = float(k) / float(b.pairCount());
        b.at(y * 16 + x, k, 0) = 0.1f + 0.2f * u * (0.5f + 0.5f * w);
        b.at(y * 16 + x, k, 1) = 0.15f + 0.2f * v;
        b.at(y * 16 + x, k, 2) = 0.2f + 0.1f * (u + v) * (1.0f - 0.5f * w);
      }
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "jpg");
  const auto src = lobe::io::openImageFolder(dir());
  EXPECT_EQ(src->format(), "ubo2003");
  EXPECT_EQ(src->width(), 16);
  const std::vector<int> map = expectSamplingFromNames(*src, b.sampling());

  double sumCodes = 0, maxCodes = 0;
  std::size_t count = 0;
  for (const fs::path& p : filesUnder(dir_)) {
    ImageName n;
    ASSERT_TRUE(lobe::io::parseImageName(p.filename().string(), n));
    int k = -1;
    for (int j = 0; j < src->pairCount(); ++j)
      if (rounded(src->sampling().light(j)) == Rounded{n.thetaL, n.phiL} &&
          rounded(src->sampling().view(j)) == Rounded{n.thetaV, n.phiV})
        k = j;
    ASSERT_GE(k, 0);
    auto in = OIIO::ImageInput::open(p.string());
    ASSERT_TRUE(in);
    std::vector<unsigned char> codes(16 * 16 * 3);
    ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, codes.data()));
    const std::vector<float> rgb = readPair(*src, k);
    for (int t = 0; t < b.texelCount(); ++t)
      for (int c = 0; c < 3; ++c) {
        const std::size_t i = std::size_t(t) * 3 + c;
        ASSERT_EQ(rgb[i], lobe::io::srgbToLinear(float(codes[i]) / 255.0f));
        const double written = 255.0 * lobe::io::linearToSrgb(b.at(t, map[k], c));
        const double err = std::abs(double(codes[i]) - written);
        sumCodes += err;
        maxCodes = std::max(maxCodes, err);
        ++count;
      }
  }
  EXPECT_EQ(count, std::size_t(b.pairCount()) * 16 * 16 * 3);
  EXPECT_LE(sumCodes / double(count), 1.5);
  EXPECT_LE(maxCodes, 8.0);
}

TEST_F(ImageFolderReader, UtiaExrIsHalfPrecisionXyzConvertedBack) {
  const Btf b = smallBtf(5, 100.0f);  // HDR values pass unclipped
  lobe::io::writeFolder(dir(), b, FolderLayout::Utia, "exr");
  const auto src = lobe::io::openImageFolder(dir());
  EXPECT_EQ(src->format(), "utia");
  const std::vector<int> map = expectSamplingFromNames(*src, b.sampling());

  Eigen::Matrix3d toXyz;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) toXyz(r, c) = lobe::io::kLinearSrgbToXyz[r][c];
  const Eigen::Matrix3d toRgb = toXyz.inverse();
  for (int k = 0; k < src->pairCount(); ++k) {
    const std::vector<float> rgb = readPair(*src, k);
    for (int t = 0; t < b.texelCount(); ++t) {
      const Eigen::Vector3d source(b.at(t, map[k], 0), b.at(t, map[k], 1), b.at(t, map[k], 2));
      const Eigen::Vector3d xyz = toXyz * source;
      for (int c = 0; c < 3; ++c) {
        // Half rounds each XYZ value by at most 2^-11 relative; the inverse
        // matrix adds those errors with its weights (plus float slack).
        const double bound =
            0x1.0p-11 * toRgb.row(c).cwiseAbs().dot(xyz.cwiseAbs()) + 1e-5 * source.norm() + 1e-7;
        EXPECT_NEAR(rgb[std::size_t(t) * 3 + c], source[c], bound)
            << "pair " << k << " texel " << t << " channel " << c;
      }
    }
  }
}

TEST_F(ImageFolderReader, AtriumHdrIsRgbePrecision) {
  const Btf b = lobe::synth::generate({"hdr", 6, 4, 11}, smallSampling());  // 1e-9 .. 1e6
  lobe::io::writeFolder(dir(), b, FolderLayout::Atrium, "hdr");
  const auto src = lobe::io::openImageFolder(dir());
  EXPECT_EQ(src->format(), "atrium");
  EXPECT_EQ(src->width(), 6);
  EXPECT_EQ(src->height(), 4);
  const std::vector<int> map = expectSamplingFromNames(*src, b.sampling());
  for (int k = 0; k < src->pairCount(); ++k) {
    const std::vector<float> rgb = readPair(*src, k);
    for (int t = 0; t < b.texelCount(); ++t) {
      const float* source = b.abrdf(t) + std::size_t(map[k]) * 3;
      const float largest = std::max({source[0], source[1], source[2]});
      for (int c = 0; c < 3; ++c) {
        // RGBE: 8 mantissa bits under the exponent of the largest channel,
        // so each channel is off by at most 2^-7 of that channel.
        EXPECT_NEAR(rgb[std::size_t(t) * 3 + c], source[c], (0x1.0p-7f + 1e-6f) * largest)
            << "pair " << k << " texel " << t << " channel " << c;
      }
    }
  }
}

TEST_F(ImageFolderReader, FlatFolderReadsLikeViewFolders) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "png");
  const auto nested = lobe::io::openImageFolder(dir());
  const fs::path flat = dir_ / "flat";
  fs::create_directories(flat);
  for (const fs::path& p : filesUnder(dir_)) fs::copy_file(p, flat / p.filename());
  const auto src = lobe::io::openImageFolder(flat.string());
  EXPECT_TRUE(src->warnings().empty());
  ASSERT_EQ(src->pairCount(), nested->pairCount());
  for (int k = 0; k < src->pairCount(); ++k) EXPECT_EQ(readPair(*src, k), readPair(*nested, k));
}

TEST_F(ImageFolderReader, ConcurrentReadsMatchSequentialOnes) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Utia, "exr");
  const auto src = lobe::io::openImageFolder(dir());
  std::vector<std::vector<float>> sequential, parallel(std::size_t(src->pairCount()));
  for (int k = 0; k < src->pairCount(); ++k) sequential.push_back(readPair(*src, k));
  for (int round = 0; round < 4; ++round) {
    tbb::parallel_for(0, src->pairCount(),
                      [&](int k) { parallel[std::size_t(k)] = readPair(*src, k); });
    EXPECT_EQ(parallel, sequential);
  }
}

TEST_F(ImageFolderReader, GreyAndRgbaImagesBecomeRgb) {
  // Two lights x one view: a grey PNG and an RGBA PNG whose alpha is 0 in
  // one texel (a premultiplying reader would return black there).
  const fs::path view = dir_ / "tv000_pv000";
  fs::create_directories(view);
  const unsigned char grey[6] = {0, 40, 80, 120, 200, 255};
  const unsigned char rgba[24] = {10,  20,  30,  255, 40,  50,  60,  0,   70,  80,  90,  128,
                                  100, 110, 120, 255, 130, 140, 150, 255, 160, 170, 180, 255};
  const auto write = [](const fs::path& p, int channels, const unsigned char* data) {
    auto out = OIIO::ImageOutput::create(p.string());
    ASSERT_TRUE(out);
    OIIO::ImageSpec spec(3, 2, channels, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:UnassociatedAlpha", 1);  // store the colour as given
    ASSERT_TRUE(out->open(p.string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, data));
    ASSERT_TRUE(out->close());
  };
  write(view / "00000 tl000 pl000 tv000 pv000.png", 1, grey);
  write(view / "00001 tl030 pl000 tv000 pv000.png", 4, rgba);
  const auto src = lobe::io::openImageFolder(dir());
  ASSERT_EQ(src->pairCount(), 2);
  const std::vector<float> g = readPair(*src, 0), c = readPair(*src, 1);
  for (int t = 0; t < 6; ++t)
    for (int ch = 0; ch < 3; ++ch) {
      EXPECT_EQ(g[std::size_t(t) * 3 + ch], lobe::io::srgbToLinear(grey[t] / 255.0f));
      EXPECT_EQ(c[std::size_t(t) * 3 + ch], lobe::io::srgbToLinear(rgba[t * 4 + ch] / 255.0f));
    }
}

TEST_F(ImageFolderReader, SignatureFollowsFilesAndOptions) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "png");
  const std::uint64_t a = lobe::io::openImageFolder(dir())->signature();
  EXPECT_EQ(lobe::io::openImageFolder(dir())->signature(), a);
  lobe::io::ReadOptions flipped;
  flipped.flipRows = true;
  EXPECT_NE(lobe::io::openImageFolder(dir(), flipped)->signature(), a);
  // Junk next to the images does not change what the data depends on.
  writeBytes(dir_ / "readme.txt", "notes");
  EXPECT_EQ(lobe::io::openImageFolder(dir())->signature(), a);
  const fs::path p = filesUnder(dir_ / "tv000_pv000").front();
  fs::last_write_time(p, fs::last_write_time(p) + std::chrono::seconds(5));
  EXPECT_NE(lobe::io::openImageFolder(dir())->signature(), a);
}

// ---- Broken folders ----

TEST_F(ImageFolderReader, MissingImageIsNamed) {
  // Written in (theta, phi) order, as Bonn's folders are, so the prefixes
  // follow l nV + v of the sorted sampling and the reader can name the
  // missing file's prefix too.
  const Sampling s = smallSampling();
  std::vector<Direction> lights = s.lights(), views = s.views();
  const auto byAngles = [](const Direction& a, const Direction& b) {
    return rounded(a).theta != rounded(b).theta ? rounded(a).theta < rounded(b).theta
                                                : rounded(a).phi < rounded(b).phi;
  };
  std::sort(lights.begin(), lights.end(), byAngles);
  std::sort(views.begin(), views.end(), byAngles);
  const Btf sorted = lobe::synth::generate({"default", 6, 4, 1}, Sampling(lights, views));
  lobe::io::writeFolder(dir(), sorted, FolderLayout::Ubo2003, "png");
  // Light 1 (30, 45), view 2 (45, 90): prefix 1 * 3 + 2.
  const std::string name = "tv045_pv090/00005 tl030 pl045 tv045 pv090.png";
  ASSERT_TRUE(fs::remove(dir_ / name));
  const std::string e = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(e, dir())) << e;
  EXPECT_TRUE(contains(e, "1 of 12")) << e;
  EXPECT_TRUE(contains(e, name)) << e;

  // In another order the prefix cannot be inferred and is left open.
  fs::remove_all(dir_);
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "png");
  ASSERT_TRUE(fs::remove(dir_ / "tv045_pv090/00009 tl030 pl045 tv045 pv090.png"));
  const std::string q = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(q, "tv045_pv090/????? tl030 pl045 tv045 pv090.png")) << q;

  // UTIA names carry no prefix; two images missing.
  fs::remove_all(dir_);
  lobe::io::writeFolder(dir(), b, FolderLayout::Utia, "png");
  ASSERT_TRUE(fs::remove(dir_ / "tv000_pv000" / "tl060_pl300_tv000_pv000.png"));
  ASSERT_TRUE(fs::remove(dir_ / "tv015_pv120" / "tl000_pl000_tv015_pv120.png"));
  // A misspelt name is the likely cause, so the skipped names are mentioned.
  writeBytes(dir_ / "tv015_pv120" / "tl000_pl000_tv015_pv12.png", "misspelt");
  const std::string u = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(u, "skipped 1 entry with another name: '" +
                              (dir_ / "tv015_pv120" / "tl000_pl000_tv015_pv12.png").string()))
      << u;
  EXPECT_TRUE(contains(u, "2 of 12")) << u;
  // The first missing one in pair order (view (0, 0) before (15, 120)).
  EXPECT_TRUE(contains(u, "tv000_pv000/tl060_pl300_tv000_pv000.png")) << u;
}

TEST_F(ImageFolderReader, DuplicatePairsNameBothFiles) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "png");
  const fs::path view = dir_ / "tv000_pv000";
  // The same angles under another prefix.
  fs::copy_file(view / "00004 tl000 pl000 tv000 pv000.png",
                view / "00077 tl000 pl000 tv000 pv000.png");
  std::string e = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(e, "tv000_pv000/00004 tl000 pl000 tv000 pv000.png")) << e;
  EXPECT_TRUE(contains(e, "tv000_pv000/00077 tl000 pl000 tv000 pv000.png")) << e;

  // The same name as .jpg and .png.
  fs::remove(view / "00077 tl000 pl000 tv000 pv000.png");
  fs::copy_file(view / "00004 tl000 pl000 tv000 pv000.png",
                view / "00004 tl000 pl000 tv000 pv000.jpg");
  e = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(e, "00004 tl000 pl000 tv000 pv000.png")) << e;
  EXPECT_TRUE(contains(e, "00004 tl000 pl000 tv000 pv000.jpg")) << e;
}

// Reads every pair; returns the messages of those that threw InputError.
std::vector<std::string> readErrors(const lobe::io::BtfSource& src) {
  std::vector<std::string> out;
  for (int k = 0; k < src.pairCount(); ++k) {
    try {
      readPair(src, k);
    } catch (const InputError& e) {
      out.push_back(e.what());
    }
  }
  return out;
}

TEST_F(ImageFolderReader, MixedImageSizesAreReported) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "png");
  const fs::path other = dir_ / "other";
  lobe::io::writeFolder(other.string(),
                        lobe::synth::generate({"default", 5, 3, 1}, smallSampling()),
                        FolderLayout::Ubo2003, "png");
  // Written light 3, view 2: prefix l nV + v = 11.
  const std::string name = "tv015_pv120/00011 tl030 pl045 tv015 pv120.png";
  const auto src = lobe::io::openImageFolder(dir());
  EXPECT_EQ(src->width(), 6);
  EXPECT_EQ(src->height(), 4);
  fs::copy_file(other / name, dir_ / name, fs::copy_options::overwrite_existing);

  // Changed after the open: found when the pair is read.
  const std::vector<std::string> errors = readErrors(*src);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_TRUE(contains(errors[0], (dir_ / name).string())) << errors[0];
  EXPECT_TRUE(contains(errors[0], "5x3")) << errors[0];
  EXPECT_TRUE(contains(errors[0], "6x4")) << errors[0];

  // Present at the open: found there.
  fs::copy_file(other / "tv000_pv000" / "00004 tl000 pl000 tv000 pv000.png",
                dir_ / "tv000_pv000" / "00004 tl000 pl000 tv000 pv000.png",
                fs::copy_options::overwrite_existing);
  fs::remove_all(other);
  const std::string e = errorOf([&] { lobe::io::openImageFolder(dir()); });
  // Pair 0 is the 5 x 3 one now, so the others are the odd ones out.
  EXPECT_TRUE(contains(e, "6x4")) << e;
  EXPECT_TRUE(contains(e, "5x3")) << e;
  EXPECT_TRUE(contains(e, "(and 9 more images with problems)")) << e;
}

TEST_F(ImageFolderReader, UnreadableJpegIsNamed) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "jpg");
  const fs::path bad = dir_ / "tv045_pv090" / "00003 tl000 pl000 tv045 pv090.jpg";
  ASSERT_TRUE(fs::exists(bad));
  const auto src = lobe::io::openImageFolder(dir());
  writeBytes(bad, "this is not a JPEG file, only some garbage bytes\n\x01\x02\x03");

  // Broken after the open: found when the pair is read.
  const std::vector<std::string> errors = readErrors(*src);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_TRUE(contains(errors[0], bad.string())) << errors[0];
  EXPECT_FALSE(contains(errors[0], "\n")) << errors[0];

  // Broken at the open, here together with the first pair's image.
  std::string e = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(e, bad.string())) << e;
  EXPECT_FALSE(contains(e, "\n")) << e;
  const fs::path first = dir_ / "tv000_pv000" / "00004 tl000 pl000 tv000 pv000.jpg";
  ASSERT_TRUE(fs::exists(first));
  writeBytes(first, std::string("\xff\xd8\xff\xe0 truncated", 14));
  e = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(e, first.string())) << e;
  EXPECT_FALSE(contains(e, "\n")) << e;
}

TEST_F(ImageFolderReader, OtherNamesAreSkippedWithAWarning) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Utia, "png");
  writeBytes(dir_ / "readme.txt", "notes");
  writeBytes(dir_ / "tv000_pv000" / "Thumbs.db", "x");
  writeBytes(dir_ / "tv000_pv000" / "tl000_pl000_tv000_pv000.jpg", "a UTIA name with .jpg");
  fs::create_directories(dir_ / "__MACOSX");
  const auto src = lobe::io::openImageFolder(dir());
  EXPECT_EQ(src->pairCount(), 12);
  const std::vector<std::string>& w = src->warnings();
  ASSERT_EQ(w.size(), 4u);
  const auto warned = [&](const fs::path& p) {
    return std::any_of(w.begin(), w.end(),
                       [&](const std::string& line) { return contains(line, p.string()); });
  };
  EXPECT_TRUE(warned(dir_ / "readme.txt"));
  EXPECT_TRUE(warned(dir_ / "tv000_pv000" / "Thumbs.db"));
  EXPECT_TRUE(warned(dir_ / "tv000_pv000" / "tl000_pl000_tv000_pv000.jpg"));
  EXPECT_TRUE(warned(dir_ / "__MACOSX"));
  for (const std::string& line : w) EXPECT_FALSE(contains(line, "\n"));
  readPair(*src, 0);
}

TEST_F(ImageFolderReader, EmptyOrJunkOnlyFolderHasNoImages) {
  const std::string expected =
      dir() + ": no BTF images found (expected UBO2003, UTIA or ATRIUM names)";
  EXPECT_EQ(errorOf([&] { lobe::io::openImageFolder(dir()); }), expected);
  writeBytes(dir_ / "Thumbs.db", "x");
  writeBytes(dir_ / "readme.txt", "notes");
  fs::create_directories(dir_ / "tv000_pv000");
  writeBytes(dir_ / "tv000_pv000" / "000 tl000 pl000 tv000 pv000.jpg", "2-digit prefix");
  EXPECT_EQ(errorOf([&] { lobe::io::openImageFolder(dir()); }), expected);
  EXPECT_TRUE(contains(errorOf([&] { lobe::io::openImageFolder((dir_ / "absent").string()); }),
                       (dir_ / "absent").string()));
}

TEST_F(ImageFolderReader, ViewFolderMustAgreeWithTheNames) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "png");
  const fs::path moved = dir_ / "tv000_pv000" / "00003 tl000 pl000 tv045 pv090.png";
  fs::rename(dir_ / "tv045_pv090" / "00003 tl000 pl000 tv045 pv090.png", moved);
  const std::string e = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(e, moved.string())) << e;
  EXPECT_TRUE(contains(e, "tv000_pv000")) << e;
}

TEST_F(ImageFolderReader, MixedLayoutsAreRefused) {
  const Btf b = smallBtf();
  lobe::io::writeFolder(dir(), b, FolderLayout::Ubo2003, "png");
  lobe::io::writeFolder(dir(), b, FolderLayout::Utia, "png");
  const std::string e = errorOf([&] { lobe::io::openImageFolder(dir()); });
  EXPECT_TRUE(contains(e, "ubo2003")) << e;
  EXPECT_TRUE(contains(e, "utia")) << e;
}

}  // namespace
