// Extreme inputs through `lobe fit`, end to end: NaN and Inf in measured images,
// duplicate and missing direction pairs (all rejected with exit code 2 and one
// line naming the file, docs/INPUT.md), and the smallest inputs (one texel, so a
// 1 x 1 pyramid) fitted without NaN or Inf.

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "CliRun.h"
#include "lobe/project/Project.h"

namespace {

namespace fs = std::filesystem;
using lobe::testing::CliResult;

class CliExtremeInput : public lobe::testing::CliTest {
 protected:
  // A UTIA folder of linear EXR images, 2 x 2 texels.
  std::string exrFolder() {
    const std::string dir = path("utia");
    const CliResult r = lobe("sample -o " + dir + " --layout utia --image exr --size 2");
    EXPECT_EQ(r.code, 0) << r.err;
    return dir;
  }
  static std::string anyImage(const std::string& dir, const std::string& ext) {
    std::vector<std::string> files;
    for (const auto& e : fs::recursive_directory_iterator(dir))
      if (e.path().extension() == ext) files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    return files.empty() ? std::string() : files[files.size() / 2];
  }
  static void poison(const std::string& file, float value, int x, int y) {
    auto in = OIIO::ImageInput::open(file);
    ASSERT_TRUE(in) << file;
    OIIO::ImageSpec spec = in->spec();
    std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    in->close();
    px[(std::size_t(y) * spec.width + x) * spec.nchannels + 1] = value;
    spec.set_format(OIIO::TypeDesc::FLOAT);
    auto out = OIIO::ImageOutput::create(file);
    ASSERT_TRUE(out && out->open(file, spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
    out->close();
  }
  void expectOneLineNaming(const CliResult& r, const std::string& what) {
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
  }
};

TEST_F(CliExtremeInput, NanInAnImageIsRejectedNamingTheFileAndPixel) {
  const std::string dir = exrFolder();
  const std::string image = anyImage(dir, ".exr");
  ASSERT_FALSE(image.empty());
  poison(image, std::numeric_limits<float>::quiet_NaN(), 1, 0);
  const CliResult r = lobe("fit " + dir + " -o " + path("x.lobe") + " --lobes 2");
  expectOneLineNaming(r, image + ": non-finite value (NaN) at pixel (1, 0)");
  EXPECT_FALSE(fs::exists(path("x.lobe")));
}

TEST_F(CliExtremeInput, InfInAnImageIsRejectedNamingTheFileAndPixel) {
  const std::string dir = exrFolder();
  const std::string image = anyImage(dir, ".exr");
  poison(image, std::numeric_limits<float>::infinity(), 0, 1);
  const CliResult r = lobe("fit " + dir + " -o " + path("x.lobe") + " --lobes 2");
  expectOneLineNaming(r, image + ": non-finite value (Inf) at pixel (0, 1)");
}

TEST_F(CliExtremeInput, MissingDirectionPairIsRejectedNamingIt) {
  const std::string dir = exrFolder();
  const std::string image = anyImage(dir, ".exr");
  ASSERT_TRUE(fs::remove(image));
  const CliResult r = lobe("fit " + dir + " -o " + path("x.lobe") + " --lobes 2");
  expectOneLineNaming(r, fs::path(image).filename().string());
}

TEST_F(CliExtremeInput, DuplicateDirectionPairIsRejectedNamingBothFiles) {
  const std::string dir = exrFolder();
  const std::string image = anyImage(dir, ".exr");
  // The same pair as .exr and .png.
  const std::string twin = fs::path(image).replace_extension(".png").string();
  {
    auto out = OIIO::ImageOutput::create(twin);
    OIIO::ImageSpec spec(2, 2, 3, OIIO::TypeDesc::UINT8);
    const unsigned char px[12] = {};
    ASSERT_TRUE(out && out->open(twin, spec) && out->write_image(OIIO::TypeDesc::UINT8, px));
  }
  const CliResult r = lobe("fit " + dir + " -o " + path("x.lobe") + " --lobes 2");
  expectOneLineNaming(r, fs::path(image).filename().string());
  EXPECT_NE(r.err.find(fs::path(twin).filename().string()), std::string::npos) << r.err;
}

TEST_F(CliExtremeInput, OneTexelIsAOneLevelPyramidFittedFinitely) {
  const CliResult r = lobe("fit @default:1 -o " + path("one.lobe") + " --report " +
                           path("one.json") + " --lobes 4");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto report = nlohmann::json::parse(lobe::testing::slurp(path("one.json")));
  ASSERT_EQ(report.at("levels").size(), 1u);
  EXPECT_EQ(report["levels"][0]["width"], 1);
  const double se = report.at("se_ratio_percent").get<double>();
  EXPECT_TRUE(std::isfinite(se));
  EXPECT_GT(se, 0.0);
  EXPECT_LT(se, 100.0);
  const lobe::Project p = lobe::loadProject(path("one.lobe"));
  EXPECT_EQ(p.width * p.height, 1);
  for (double v : p.params) ASSERT_TRUE(std::isfinite(v));
}

}  // namespace
