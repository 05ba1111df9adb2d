// `lobe report` (docs/CLI.md) on real reports: two quick fits (`fit --report`) and the baselines of
// `eval --baseline pca,tensor --json`, drawn as SVG and PNG; bad input is exit 2 with one line
// that names the file and the key.

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <vector>

#include "CliRun.h"
#include "SvgPaths.h"
#include "lobe/metrics/ErrorTimePlot.h"

namespace {

namespace fs = std::filesystem;
using lobe::testing::CliResult;
using lobe::testing::slurp;
using nlohmann::json;

// Two fits (16x16 texels, J = 4, one pass, optimized and fixed: a few seconds each) and one eval with
// both baselines, shared by every test of the suite.
class CliReport : public lobe::testing::CliSuiteTest<CliReport> {
 protected:
  static void SetUpTestSuite() {
    CliSuiteTest::SetUpTestSuite();
    // 16x16, J = 4: the finest level lasts several trace intervals (0.25 s); a
    // 4x4 or 8x8 one can end within one and plot as one point.
    const std::string fit = "fit @default:16 --lobes 4 --passes 1 ";
    setup_ = lobe(fit + "-o " + path("opt.lobe") + " --report " + path("opt.json"));
    if (setup_.code == 0)
      setup_ =
          lobe(fit + "--param fixed -o " + path("fixed.lobe") + " --report " + path("fixed.json"));
    if (setup_.code == 0) {
      setup_ = lobe("eval " + path("opt.lobe") + " --baseline pca,tensor --json");
      std::ofstream(path("eval.json")) << setup_.out;
    }
  }
  void SetUp() override { ASSERT_EQ(setup_.code, 0) << setup_.err; }

  static std::string write(const std::string& name, const std::string& text) {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  // The four runs: two fits, then the PCA and the Tucker points of the eval.
  static std::string runs() {
    return path("opt.json") + " " + path("fixed.json") + " '" + path("eval.json") +
           "#/baselines/0' '" + path("eval.json") + "#/baselines/1'";
  }

  static inline CliResult setup_;
};

TEST_F(CliReport, SvgDrawsBothFitsAndBothBaselines) {
  const std::string svg = path("plot.svg");
  const CliResult r = lobe("report " + runs() + " -o " + svg + " --title 'Default sample, 16x16'" +
                           " --labels optimized,fixed,PCA,Tucker");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, svg + "\n");
  const std::string text = slurp(svg);
  // One path per fit in its colour, with a vertex per trace sample of the finest level (Cairo
  // merges collinear segments, so at most that many), beside its legend sample.
  const std::vector<lobe::testing::SvgPath> paths = lobe::testing::svgPaths(text);
  const json opt = json::parse(slurp(path("opt.json")));
  const json fixed = json::parse(slurp(path("fixed.json")));
  auto finestSamples = [](const json& report) {
    int finest = 0;
    for (const json& s : report.at("trace")) finest = std::max(finest, s.at("level").get<int>());
    std::size_t n = 0;
    for (const json& s : report.at("trace")) n += s.at("level").get<int>() == finest;
    return n;
  };
  const std::size_t samples[2] = {finestSamples(opt), finestSamples(fixed)};
  for (std::size_t i = 0; i < 2; ++i) {
    std::vector<std::size_t> vertices;
    for (const lobe::testing::SvgPath& p : paths)
      if (lobe::testing::sameColour(p.stroke, lobe::metrics::ErrorTimePlot::colour(i)) &&
          p.strokeWidth == 1.8)
        vertices.push_back(p.vertices.size());
    ASSERT_EQ(vertices.size(), 2u) << "fit " << i;
    EXPECT_GE(vertices[0], 2u) << "fit " << i;
    EXPECT_LE(vertices[0], samples[i]) << "fit " << i;
    EXPECT_EQ(vertices[1], 2u) << "fit " << i;
  }
  // The two baselines: a square each on the plot and in the legend.
  for (std::size_t i = 2; i < 4; ++i)
    EXPECT_EQ(std::count_if(paths.begin(), paths.end(),
                            [&](const lobe::testing::SvgPath& p) {
                              return lobe::testing::sameColour(
                                  p.fill, lobe::metrics::ErrorTimePlot::colour(i));
                            }),
              2)
        << "baseline " << i;
  // The text is drawn as glyphs, and is the title and the description of the SVG.
  EXPECT_GT(lobe::testing::svgGlyphOrigins(text).size(), 100u);
  EXPECT_NE(text.find("<desc>SE ratio (%) against wall time (s)\n"), std::string::npos);
  EXPECT_NE(text.find("<title>Default sample, 16x16</title>"), std::string::npos);
  // Legend rows carry the labels and the final figures of each report.
  // Three significant digits, as the legend writes them.
  const double final = opt.at("se_ratio_percent").get<double>();
  char se[32];
  std::snprintf(se, sizeof se, final >= 10 ? "%.1f" : final >= 1 ? "%.2f" : "%.3g", final);
  EXPECT_NE(text.find("\noptimized:  SE " + std::string(se) + " %"), std::string::npos) << se;
  EXPECT_NE(text.find("\nPCA:  SE "), std::string::npos);
  EXPECT_NE(text.find("\nTucker:  SE "), std::string::npos);
  EXPECT_EQ(text.substr(text.size() - 7), "</svg>\n");
}

TEST_F(CliReport, PngHasTheRequestedSize) {
  const std::string png = path("plot.png");
  const CliResult r = lobe("report " + runs() + " -o " + png + " --width 640 --height 400");
  ASSERT_EQ(r.code, 0) << r.err;
  auto in = OIIO::ImageInput::open(png);
  ASSERT_TRUE(in) << OIIO::geterror();
  EXPECT_EQ(in->spec().width, 640);
  EXPECT_EQ(in->spec().height, 400);
  EXPECT_GE(in->spec().nchannels, 3);
}

TEST_F(CliReport, DefaultLabelsNameTheFileAndTheFit) {
  const std::string svg = path("default.svg");
  ASSERT_EQ(lobe("report " + path("opt.json") + " " + path("fixed.json") + " -o " + svg).code, 0);
  const std::string text = slurp(svg);
  EXPECT_NE(text.find("\nopt.json J=4 Np=3 optimized cpu:  SE "), std::string::npos);
  EXPECT_NE(text.find("\nfixed.json J=4 Np=3 fixed cpu:  SE "), std::string::npos);
}

TEST_F(CliReport, BadInputIsExitTwoWithOneLineNamingTheFileAndKey) {
  const std::string noKeys = write("no-keys.json", R"({"lobes": 8})");
  const std::string emptyTrace = write("empty-trace.json", R"({"trace": []})");
  const std::string zeroSe =
      write("zero-se.json", R"({"trace": [{"t": 0, "se_ratio_percent": 0}]})");
  const std::string notJson = write("not-json.json", "SE ratio 4 %");
  const std::string missing = path("missing.json");
  const std::string good = path("opt.json");
  struct Case {
    std::string args, message;
  };
  const std::vector<Case> cases = {
      {missing + " -o " + path("x.svg"), missing + ": cannot open report"},
      {notJson + " -o " + path("x.svg"), notJson + ": not JSON"},
      {noKeys + " -o " + path("x.svg"), noKeys + ": has neither 'trace' nor 'se_ratio_percent'"},
      {emptyTrace + " -o " + path("x.png"), emptyTrace + ": 'trace' is empty"},
      {zeroSe + " -o " + path("x.svg"),
       zeroSe + ": 'trace[0].se_ratio_percent' is 0, but the error axis is logarithmic"},
      {good + " -o " + path("x.jpg"), path("x.jpg") + ": unknown plot format '.jpg'"},
      {good + " -o " + path("x.svg") + " --labels a,b", "--labels gives 2 labels for 1 reports"},
      {good, "report: -o PLOT.svg|PLOT.png is required"},
      {"-o " + path("x.svg"), "report: expected one or more REPORT.json files"},
      {good + " -o " + path("x.svg") + " --width 10", "--width expects pixels in 200..8192"},
  };
  for (const Case& c : cases) {
    const CliResult r = lobe("report " + c.args);
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(path("x.svg")));
  EXPECT_FALSE(fs::exists(path("x.png")));
  EXPECT_FALSE(fs::exists(path("x.jpg")));
}

}  // namespace
