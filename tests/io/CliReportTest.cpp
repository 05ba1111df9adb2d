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

namespace {

namespace fs = std::filesystem;
using lobe::testing::CliResult;
using lobe::testing::slurp;
using nlohmann::json;

// Two fits (4x4 texels, J = 2, one pass, optimized and fixed: about 3 s each) and one eval with
// both baselines, shared by every test of the suite.
class CliReport : public lobe::testing::CliSuiteTest<CliReport> {
 protected:
  static void SetUpTestSuite() {
    CliSuiteTest::SetUpTestSuite();
    const std::string fit = "fit @default:4 --lobes 2 --passes 1 ";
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

std::vector<std::string> pointsAttributes(const std::string& svg) {
  std::vector<std::string> values;
  const std::regex polyline("<polyline[^>]*points=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), polyline);
       it != std::sregex_iterator(); ++it)
    values.push_back((*it)[1]);
  return values;
}

TEST_F(CliReport, SvgDrawsBothFitsAndBothBaselines) {
  const std::string svg = path("plot.svg");
  const CliResult r = lobe("report " + runs() + " -o " + svg + " --title 'Default sample, 4x4'" +
                           " --labels optimized,fixed,PCA,Tucker");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, svg + "\n");
  const std::string text = slurp(svg);
  // One polyline per fit, with one vertex per trace sample of the finest level.
  const std::vector<std::string> points = pointsAttributes(text);
  ASSERT_EQ(points.size(), 2u);
  const json opt = json::parse(slurp(path("opt.json")));
  const json fixed = json::parse(slurp(path("fixed.json")));
  auto vertices = [](const std::string& p) {
    return std::count(p.begin(), p.end(), ',');  // one comma per "x,y"
  };
  auto finestSamples = [](const json& report) {
    int finest = 0;
    for (const json& s : report.at("trace")) finest = std::max(finest, s.at("level").get<int>());
    long n = 0;
    for (const json& s : report.at("trace")) n += s.at("level").get<int>() == finest;
    return n;
  };
  EXPECT_EQ(vertices(points[0]), finestSamples(opt));
  EXPECT_EQ(vertices(points[1]), finestSamples(fixed));
  EXPECT_NE(text.find(">wall time (s)</text>"), std::string::npos);
  EXPECT_NE(text.find(">SE ratio (%)</text>"), std::string::npos);
  EXPECT_NE(text.find(">Default sample, 4x4</text>"), std::string::npos);
  // Legend rows carry the labels and the final figures of each report.
  // Three significant digits, as the legend writes them.
  const double final = opt.at("se_ratio_percent").get<double>();
  char se[32];
  std::snprintf(se, sizeof se, final >= 10 ? "%.1f" : final >= 1 ? "%.2f" : "%.3g", final);
  EXPECT_NE(text.find(">optimized:  SE " + std::string(se) + " %"), std::string::npos) << se;
  EXPECT_NE(text.find(">PCA:  SE "), std::string::npos);
  EXPECT_NE(text.find(">Tucker:  SE "), std::string::npos);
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
  EXPECT_NE(text.find(">opt.json J=2 Np=3 optimized cpu:  SE "), std::string::npos);
  EXPECT_NE(text.find(">fixed.json J=2 Np=3 fixed cpu:  SE "), std::string::npos);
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
