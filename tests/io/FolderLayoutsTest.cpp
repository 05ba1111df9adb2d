// The UBO2003, UTIA and ATRIUM folder writers: file names, image sizes, pixel order
// and values, read back through OpenImageIO.

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "TempDir.h"
#include "lobe/btf/Btf.h"
#include "lobe/io/FolderLayouts.h"
#include "lobe/util/Error.h"

namespace {

namespace fs = std::filesystem;
using lobe::Btf;
using lobe::Direction;
using lobe::Sampling;
using lobe::io::FolderLayout;

using FolderLayouts = lobe::testing::TempDirTest<>;

// 5 x 3 texels (not square, so a transposed image fails), 3 lights x 2 views.
// Light 2 sits at phi 359.6, which rounds to 360 and must be named pl000.
Btf tinyBtf(float scale) {
  Btf b(5, 3,
        Sampling({Direction::fromDegrees(0, 0), Direction::fromDegrees(30, 45.4),
                  Direction::fromDegrees(75, 359.6)},
                 {Direction::fromDegrees(0, 0), Direction::fromDegrees(45, 90)}));
  for (int t = 0; t < b.texelCount(); ++t)
    for (int k = 0; k < b.pairCount(); ++k)
      for (int c = 0; c < 3; ++c)
        b.at(t, k, c) = scale * (0.02f + 0.96f * float((t * 7 + k * 5 + c * 3) % 17) / 16.0f);
  return b;
}

struct Image {
  int width = 0, height = 0;
  std::vector<std::string> channels;
  std::vector<float> pixels;  // as stored: 8-bit reads as code / 255
};

Image readImage(const fs::path& p) {
  auto in = OIIO::ImageInput::open(p.string());
  if (!in) {
    ADD_FAILURE() << "cannot open " << p << ": " << OIIO::geterror();
    return {};
  }
  const OIIO::ImageSpec& spec = in->spec();
  Image img{spec.width, spec.height, spec.channelnames, {}};
  img.pixels.resize(std::size_t(spec.width) * spec.height * spec.nchannels);
  EXPECT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.pixels.data()));
  return img;
}

std::size_t countFiles(const fs::path& dir) {
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

// Checks an 8-bit sRGB image of pair k against the source, in both the
// encoded domain (half a code of rounding) and after decoding to linear.
void expectSrgbMatches(const Image& img, const Btf& b, int k) {
  ASSERT_EQ(img.width, b.width());
  ASSERT_EQ(img.height, b.height());
  ASSERT_EQ(img.pixels.size(), std::size_t(b.texelCount()) * 3);
  for (int y = 0; y < b.height(); ++y)
    for (int x = 0; x < b.width(); ++x)
      for (int c = 0; c < 3; ++c) {
        const float stored = img.pixels[(std::size_t(y) * b.width() + x) * 3 + c];
        const float source = std::min(b.at(y * b.width() + x, k, c), 1.0f);
        EXPECT_NEAR(stored, lobe::io::linearToSrgb(source), 0.5f / 255 + 1e-6f);
        // The steepest linear step per code is 2.4 / 255 at white.
        EXPECT_NEAR(lobe::io::srgbToLinear(stored), source, 0.5f * 2.4f / 255);
      }
}

TEST_F(FolderLayouts, Ubo2003PngNamesAndPixels) {
  const Btf b = tinyBtf(1.0f);
  lobe::io::writeFolder(dir_.string(), b, FolderLayout::Ubo2003, "png");
  EXPECT_EQ(countFiles(dir_), 6u);
  // Prefix l nV + v: light 1, view 1 -> 3; light 2, view 0 -> 4.
  const fs::path a = dir_ / "tv045_pv090" / "00003 tl030 pl045 tv045 pv090.png";
  const fs::path c = dir_ / "tv000_pv000" / "00004 tl075 pl000 tv000 pv000.png";
  ASSERT_TRUE(fs::exists(a));
  ASSERT_TRUE(fs::exists(c));
  expectSrgbMatches(readImage(a), b, b.sampling().pairIndex(1, 1));
  expectSrgbMatches(readImage(c), b, b.sampling().pairIndex(2, 0));
}

TEST_F(FolderLayouts, Ubo2003JpegIsReadableAndClose) {
  const Btf b = tinyBtf(1.0f);
  lobe::io::writeFolder(dir_.string(), b, FolderLayout::Ubo2003, ".JPG");
  EXPECT_EQ(countFiles(dir_), 6u);
  const fs::path p = dir_ / "tv000_pv000" / "00000 tl000 pl000 tv000 pv000.jpg";
  const Image img = readImage(p);
  ASSERT_EQ(img.width, 5);
  ASSERT_EQ(img.height, 3);
  // JPEG is lossy (and subsamples chroma), so compare the image means.
  double stored = 0, source = 0;
  for (int t = 0; t < b.texelCount(); ++t)
    for (int c = 0; c < 3; ++c) {
      stored += img.pixels[t * 3 + c];
      source += lobe::io::linearToSrgb(b.at(t, 0, c));
    }
  EXPECT_NEAR(stored / (b.texelCount() * 3), source / (b.texelCount() * 3), 0.03);
}

TEST_F(FolderLayouts, UtiaPngNamesAndPixelsClampAboveOne) {
  const Btf b = tinyBtf(1.6f);  // part of the values above 1 must clip to white
  lobe::io::writeFolder(dir_.string(), b, FolderLayout::Utia, "png");
  EXPECT_EQ(countFiles(dir_), 6u);
  const fs::path p = dir_ / "tv045_pv090" / "tl030_pl045_tv045_pv090.png";
  ASSERT_TRUE(fs::exists(p));
  const Image img = readImage(p);
  expectSrgbMatches(img, b, b.sampling().pairIndex(1, 1));
  EXPECT_EQ(*std::max_element(img.pixels.begin(), img.pixels.end()), 1.0f);
}

TEST_F(FolderLayouts, UtiaExrHoldsXyzThatConvertsBack) {
  const Btf b = tinyBtf(100.0f);  // HDR values pass unclipped
  lobe::io::writeFolder(dir_.string(), b, FolderLayout::Utia, "exr");
  EXPECT_EQ(countFiles(dir_), 6u);
  const fs::path p = dir_ / "tv000_pv000" / "tl075_pl000_tv000_pv000.exr";
  ASSERT_TRUE(fs::exists(p));
  const Image img = readImage(p);
  ASSERT_EQ(img.width, 5);
  ASSERT_EQ(img.height, 3);
  EXPECT_EQ(img.channels, (std::vector<std::string>{"X", "Y", "Z"}));

  Eigen::Matrix3f toXyz;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) toXyz(r, c) = lobe::io::kLinearSrgbToXyz[r][c];
  // The white point: RGB (1, 1, 1) must map to D65, XYZ (0.9505, 1, 1.089).
  EXPECT_TRUE(
      (toXyz * Eigen::Vector3f::Ones()).isApprox(Eigen::Vector3f(0.9505f, 1.0f, 1.089f), 1e-3f));
  const Eigen::Matrix3f toRgb = toXyz.inverse();
  const int k = b.sampling().pairIndex(2, 0);
  for (int t = 0; t < b.texelCount(); ++t) {
    const Eigen::Vector3f xyz(img.pixels[t * 3], img.pixels[t * 3 + 1], img.pixels[t * 3 + 2]);
    const Eigen::Vector3f rgb = toRgb * xyz;
    for (int c = 0; c < 3; ++c) {
      // Half rounds each XYZ value by at most 2^-11 relative; the inverse
      // matrix adds those errors up with its weights (plus float slack).
      const float bound = 0x1.0p-11f * toRgb.row(c).cwiseAbs().dot(xyz.cwiseAbs()) + 1e-4f;
      EXPECT_NEAR(rgb[c], b.at(t, k, c), bound) << "texel " << t << " channel " << c;
    }
  }
}

TEST_F(FolderLayouts, AtriumHoldsLinearRgbeWithBonnNames) {
  const Btf b = tinyBtf(1000.0f);  // HDR values pass unclipped
  lobe::io::writeFolder(dir_.string(), b, FolderLayout::Atrium, ".HDR");
  EXPECT_EQ(countFiles(dir_), 6u);
  // The Bonn names and prefixes of Ubo2003.
  const fs::path p = dir_ / "tv045_pv090" / "00003 tl030 pl045 tv045 pv090.hdr";
  ASSERT_TRUE(fs::exists(p));
  const Image img = readImage(p);
  ASSERT_EQ(img.width, 5);
  ASSERT_EQ(img.height, 3);
  ASSERT_EQ(img.pixels.size(), std::size_t(b.texelCount()) * 3);
  const int k = b.sampling().pairIndex(1, 1);
  for (int t = 0; t < b.texelCount(); ++t) {
    const float* source = b.abrdf(t) + std::size_t(k) * 3;
    const float largest = std::max({source[0], source[1], source[2]});
    for (int c = 0; c < 3; ++c)
      // RGBE: 8 mantissa bits under the largest channel's exponent.
      EXPECT_NEAR(img.pixels[std::size_t(t) * 3 + c], source[c], (0x1.0p-7f + 1e-6f) * largest)
          << "texel " << t << " channel " << c;
  }
}

TEST_F(FolderLayouts, RejectsBadExtensionsAndNameClashes) {
  const Btf b = tinyBtf(1.0f);
  EXPECT_THROW(lobe::io::writeFolder(dir_.string(), b, FolderLayout::Atrium, "exr"),
               lobe::InputError);
  EXPECT_THROW(lobe::io::writeFolder(dir_.string(), b, FolderLayout::Ubo2003, "hdr"),
               lobe::InputError);
  EXPECT_THROW(lobe::io::writeFolder(dir_.string(), b, FolderLayout::Utia, "jpg"),
               lobe::InputError);
  EXPECT_THROW(lobe::io::writeFolder(dir_.string(), b, FolderLayout::Ubo2003, "exr"),
               lobe::InputError);
  Btf clash(2, 2,
            Sampling({Direction::fromDegrees(0, 0)},
                     {Direction::fromDegrees(10.2, 0), Direction::fromDegrees(9.8, 0)}));
  try {
    lobe::io::writeFolder(dir_.string(), clash, FolderLayout::Utia, "png");
    ADD_FAILURE() << "two views named tv010_pv000 were accepted";
  } catch (const lobe::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("view 1"), std::string::npos) << e.what();
  }
}

}  // namespace
