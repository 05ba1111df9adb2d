// The error-against-time plot of `lobe report`: the model built from report JSON (curves, final
// figures, axes and ticks), the bad-input contract, and the drawing checked on both outputs (the
// SVG's paths and glyph positions, the PNG's pixels along the curves and where text is).

#include "SvgPaths.h"
#include "TempDir.h"
#include "lobe/metrics/ErrorTimePlot.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "lobe/util/Error.h"

namespace lobe::metrics {
namespace {

using lobe::testing::sameColour;
using lobe::testing::svgGlyphOrigins;
using lobe::testing::SvgPath;
using lobe::testing::svgPaths;
using lobe::testing::SvgPoint;
using nlohmann::json;
namespace fs = std::filesystem;

constexpr std::array<float, 3> kBlack = {0.0f, 0.0f, 0.0f};

json fitReport(const std::vector<std::pair<double, double>>& trace) {
  json j = {{"se_ratio_percent", 4.49},
            {"fit_seconds", 171.9},
            {"compression_ratio", 193.0},
            {"lobes", 8},
            {"variates", 3},
            {"parameterization", "optimized"},
            {"backend", "cpu"}};
  j["trace"] = json::array();
  for (const auto& [t, se] : trace) j["trace"].push_back({{"t", t}, {"se_ratio_percent", se}});
  return j;
}

json pointReport(double seconds, double se) {
  return {{"method", "pca"}, {"se_ratio_percent", se}, {"fit_seconds", seconds}};
}

// The message of the InputError that `f` throws, or "" when it throws none.
template <typename F>
std::string inputErrorOf(F f) {
  try {
    f();
  } catch (const lobe::InputError& e) {
    return e.what();
  }
  return "";
}

// Every element is closed in order (XML's nesting rule); comments and the declaration aside.
bool tagsBalance(const std::string& xml) {
  std::vector<std::string> open;
  const std::regex tag("<(/?)([a-zA-Z][a-zA-Z0-9:-]*)[^>]*?(/?)>");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), tag); it != std::sregex_iterator();
       ++it) {
    const std::smatch& m = *it;
    if (m[3] == "/") continue;  // self-closing
    if (m[1] == "/") {
      if (open.empty() || open.back() != m[2]) return false;
      open.pop_back();
    } else {
      open.push_back(m[2]);
    }
  }
  return open.empty();
}

class ErrorTimePlotFiles : public lobe::testing::TempDirTest<> {
 protected:
  std::string write(const std::string& name, const std::string& text) const {
    const std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
};

TEST(ErrorTimePlot, RunFromAFitReportKeepsTheTraceAndFinalFigures) {
  const PlotRun run = ErrorTimePlot::runFromReport(
      fitReport({{0.0, 100.0}, {0.5, 3.0}, {1.5, 9.0}, {171.0, 4.5}}), "/tmp/opt.json");
  EXPECT_FALSE(run.isPoint);
  ASSERT_EQ(run.curve.size(), 4u);
  EXPECT_DOUBLE_EQ(run.curve[1].t, 0.5);
  EXPECT_DOUBLE_EQ(run.curve[1].seRatioPercent, 3.0);
  EXPECT_DOUBLE_EQ(run.seRatioPercent, 4.49);  // the top-level key, not the last sample
  EXPECT_DOUBLE_EQ(run.seconds, 171.9);
  ASSERT_TRUE(run.compressionRatio.has_value());
  EXPECT_DOUBLE_EQ(*run.compressionRatio, 193.0);
  EXPECT_EQ(run.label, "opt.json J=8 Np=3 optimized cpu");
}

TEST(ErrorTimePlot, FinalFiguresFallBackToTheLastSample) {
  const PlotRun run = ErrorTimePlot::runFromReport(
      {{"trace",
        {{{"t", 1.0}, {"se_ratio_percent", 7.0}}, {{"t", 2.0}, {"se_ratio_percent", 6.0}}}}},
      "x.json");
  EXPECT_DOUBLE_EQ(run.seRatioPercent, 6.0);
  EXPECT_DOUBLE_EQ(run.seconds, 2.0);
  EXPECT_FALSE(run.compressionRatio.has_value());
  EXPECT_EQ(run.label, "x.json");
}

TEST(ErrorTimePlot, APointReportIsOneMarker) {
  const PlotRun run = ErrorTimePlot::runFromReport(pointReport(2.0, 14.21), "pca.json");
  EXPECT_TRUE(run.isPoint);
  ASSERT_EQ(run.curve.size(), 1u);
  EXPECT_DOUBLE_EQ(run.curve[0].t, 2.0);
  EXPECT_DOUBLE_EQ(run.curve[0].seRatioPercent, 14.21);
  EXPECT_EQ(run.label, "pca.json pca");
}

TEST(ErrorTimePlot, ErrorAxisIsLogarithmicWithDecadeTicks) {
  const ErrorTimePlot plot(
      {ErrorTimePlot::runFromReport(fitReport({{0, 30.0}, {1, 0.5}, {2, 0.7}}), "a.json")});
  const PlotAxis& e = plot.errorAxis();
  EXPECT_TRUE(e.logarithmic);
  EXPECT_DOUBLE_EQ(e.lo, 0.1);
  EXPECT_DOUBLE_EQ(e.hi, 100.0);
  std::vector<std::string> labels;
  int minor = 0;
  for (const PlotTick& t : e.ticks) {
    if (t.label.empty())
      ++minor;
    else
      labels.push_back(t.label);
  }
  EXPECT_EQ(labels, (std::vector<std::string>{"0.1", "1", "10", "100"}));
  EXPECT_EQ(minor, 3 * 8);  // 2..9 in each of three decades
  EXPECT_NEAR(e.fraction(1.0), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(e.fraction(10.0), 2.0 / 3.0, 1e-12);
  EXPECT_EQ(e.title, "SE ratio (%)");
}

TEST(ErrorTimePlot, OneDecadeAlsoLabelsTwoAndFive) {
  const ErrorTimePlot plot(
      {ErrorTimePlot::runFromReport(fitReport({{0, 8.0}, {1, 2.0}}), "a.json")});
  std::vector<std::string> labels;
  for (const PlotTick& t : plot.errorAxis().ticks)
    if (!t.label.empty()) labels.push_back(t.label);
  EXPECT_EQ(labels, (std::vector<std::string>{"1", "2", "5", "10"}));
}

TEST(ErrorTimePlot, TimeAxisIsLinearWithNiceTicks) {
  const ErrorTimePlot plot(
      {ErrorTimePlot::runFromReport(fitReport({{0, 100.0}, {0.001, 5.0}, {172.0, 4.0}}), "a.json"),
       ErrorTimePlot::runFromReport(pointReport(2.0, 14.0), "p.json")});
  const PlotAxis& t = plot.timeAxis();
  EXPECT_FALSE(t.logarithmic);  // one curve: no durations to compare
  EXPECT_DOUBLE_EQ(t.lo, 0.0);
  EXPECT_DOUBLE_EQ(t.hi, 200.0);
  std::vector<double> ticks;
  for (const PlotTick& tick : t.ticks) ticks.push_back(tick.value);
  EXPECT_EQ(ticks, (std::vector<double>{0, 50, 100, 150, 200}));
  EXPECT_EQ(t.ticks[1].label, "50");
  EXPECT_EQ(t.title, "wall time (s)");
}

TEST(ErrorTimePlot, TimeAxisTurnsLogarithmicForVeryDifferentDurations) {
  const ErrorTimePlot plot(
      {ErrorTimePlot::runFromReport(fitReport({{0, 100.0}, {0.001, 9.0}, {38.0, 9.5}}), "a.json"),
       ErrorTimePlot::runFromReport(fitReport({{0, 100.0}, {0.002, 5.0}, {1304.0, 5.3}}),
                                    "b.json")});
  const PlotAxis& t = plot.timeAxis();
  EXPECT_TRUE(t.logarithmic);
  // Two decades below the shortest run (38 s): 0.38 s, rounded down to 0.1 s.
  EXPECT_DOUBLE_EQ(t.lo, 0.1);
  EXPECT_DOUBLE_EQ(t.hi, 10000.0);
  const ErrorTimePlot::Frame f = plot.frame(800, 500);
  EXPECT_DOUBLE_EQ(f.x(0.0), f.left);  // t = 0 sits on the left edge
  EXPECT_NEAR(f.x(10.0), f.left + 0.4 * (f.right - f.left), 1e-9);
}

TEST(ErrorTimePlot, FrameMapsTheAxesOntoThePlotArea) {
  const ErrorTimePlot plot(
      {ErrorTimePlot::runFromReport(fitReport({{0, 50.0}, {20, 1.0}}), "a.json")}, "title");
  const ErrorTimePlot::Frame f = plot.frame(960, 600);
  EXPECT_DOUBLE_EQ(f.x(plot.timeAxis().lo), f.left);
  EXPECT_DOUBLE_EQ(f.x(plot.timeAxis().hi), f.right);
  EXPECT_DOUBLE_EQ(f.y(plot.errorAxis().lo), f.bottom);
  EXPECT_DOUBLE_EQ(f.y(plot.errorAxis().hi), f.top);
  EXPECT_LT(f.left, f.right);
  EXPECT_LT(f.top, f.bottom);
  EXPECT_LT(f.bottom, f.legendTop);
  EXPECT_LE(f.legendTop + f.legendLineHeight, 600.0);
}

TEST(ErrorTimePlot, BadReportsNameTheFileAndTheKey) {
  struct Case {
    json report;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {json::array(), "bad.json: a report must be a JSON object"},
      {{{"lobes", 8}}, "bad.json: has neither 'trace' nor 'se_ratio_percent'"},
      {{{"trace", json::array()}}, "bad.json: 'trace' is empty"},
      {{{"trace", 3}}, "bad.json: 'trace' is not a list"},
      {{{"trace", {{{"t", 1.0}}}}}, "bad.json: 'trace[0]' needs 't' and 'se_ratio_percent'"},
      {{{"trace",
         {{{"t", 1.0}, {"se_ratio_percent", 2.0}}, {{"t", 2.0}, {"se_ratio_percent", 0.0}}}}},
       "bad.json: 'trace[1].se_ratio_percent' is 0, but the error axis is logarithmic"},
      {{{"trace", {{{"t", "soon"}, {"se_ratio_percent", 2.0}}}}},
       "bad.json: 'trace[0].t' is not a number"},
      {{{"trace", {{{"t", -1.0}, {"se_ratio_percent", 2.0}}}}},
       "bad.json: 'trace[0].t' is negative"},
      {{{"se_ratio_percent", 3.0}}, "bad.json: has 'se_ratio_percent' but no 'fit_seconds'"},
      {{{"se_ratio_percent", -3.0}, {"fit_seconds", 1.0}},
       "bad.json: 'se_ratio_percent' is -3, but the error axis is logarithmic"},
  };
  for (const Case& c : cases) {
    const std::string message =
        inputErrorOf([&] { ErrorTimePlot::runFromReport(c.report, "bad.json"); });
    EXPECT_EQ(message.rfind(c.expected, 0), 0u) << c.report.dump() << " -> '" << message << "'";
  }
}

TEST_F(ErrorTimePlotFiles, BadFilesNameTheFile) {
  const std::string missing = path("missing.json");
  EXPECT_EQ(inputErrorOf([&] { ErrorTimePlot::fromFiles({missing}); }),
            missing + ": cannot open report");
  const std::string text = write("text.json", "SE ratio 4 %\n");
  EXPECT_EQ(inputErrorOf([&] { ErrorTimePlot::fromFiles({text}); }).rfind(text + ": not JSON", 0),
            0u);
  const std::string good = write("good.json", fitReport({{0, 5.0}, {1, 4.0}}).dump());
  EXPECT_EQ(inputErrorOf([&] { ErrorTimePlot::fromFiles({good + "#/baselines/0"}); }),
            good + ": has no entry '/baselines/0'");
  EXPECT_EQ(inputErrorOf([&] {
              ErrorTimePlot::fromFiles({good}, {"a", "b"});
            }),
            "report: --labels gives 2 labels for 1 reports");
  EXPECT_NE(inputErrorOf([&] { ErrorTimePlot::fromFiles({}); }), "");
  const ErrorTimePlot plot = ErrorTimePlot::fromFiles({good});
  const std::string jpg = path("plot.jpg");
  EXPECT_EQ(inputErrorOf([&] { plot.write(jpg, 640, 400); }),
            jpg + ": unknown plot format '.jpg' (use .svg or .png)");
  EXPECT_FALSE(fs::exists(jpg));
}

TEST_F(ErrorTimePlotFiles, PointerSelectsABaselineAndLabelsReplaceTheDefaults) {
  json eval = fitReport({{0, 5.0}, {1, 4.0}});
  eval["baselines"] = {pointReport(0.5, 14.0), pointReport(0.7, 9.0)};
  eval["baselines"][1]["method"] = "tensor";
  const std::string file = write("eval.json", eval.dump());
  const ErrorTimePlot plot = ErrorTimePlot::fromFiles({file, file + "#/baselines/1"});
  ASSERT_EQ(plot.runs().size(), 2u);
  EXPECT_FALSE(plot.runs()[0].isPoint);
  EXPECT_TRUE(plot.runs()[1].isPoint);
  EXPECT_DOUBLE_EQ(plot.runs()[1].seRatioPercent, 9.0);
  EXPECT_EQ(plot.runs()[1].label, "eval.json tensor");
  const ErrorTimePlot labelled =
      ErrorTimePlot::fromFiles({file, file + "#/baselines/0"}, {"ours", "PCA"}, "Default sample");
  EXPECT_EQ(labelled.runs()[0].label, "ours");
  EXPECT_EQ(labelled.runs()[1].label, "PCA");
  EXPECT_EQ(labelled.title(), "Default sample");
  EXPECT_EQ(labelled.legendText(0), "ours:  SE 4.49 %, 171.9 s, 193:1");
  EXPECT_EQ(labelled.legendText(1), "PCA:  SE 14.0 %, 0.50 s");
}

ErrorTimePlot sampleplot() {
  return ErrorTimePlot(
      {ErrorTimePlot::runFromReport(fitReport({{0, 50.0}, {10, 5.0}, {20, 1.0}}), "a.json"),
       ErrorTimePlot::runFromReport(fitReport({{0, 80.0}, {4, 20.0}, {8, 10.0}, {12, 8.0}}),
                                    "b & c.json"),
       ErrorTimePlot::runFromReport(pointReport(5.0, 2.0), "pca.json")},
      "Error <against> time");
}

// Whether some glyph of the drawing's text has its origin within `tolerance` of (x, y).
bool glyphNear(const std::vector<SvgPoint>& glyphs, double x, double y, double tolerance) {
  return std::any_of(glyphs.begin(), glyphs.end(), [&](const SvgPoint& g) {
    return std::abs(g.first - x) < tolerance && std::abs(g.second - y) < tolerance;
  });
}

TEST(ErrorTimePlot, SvgDrawsEachCurveAtTheFramesCoordinates) {
  const ErrorTimePlot plot = sampleplot();
  const std::string svg = plot.svg(960, 600);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
  EXPECT_NE(svg.find("width=\"960\" height=\"600\" viewBox=\"0 0 960 600\""), std::string::npos);
  EXPECT_TRUE(tagsBalance(svg));
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
  // The text, drawn as glyph outlines, is also the SVG's title and description.
  EXPECT_NE(svg.find("<title>Error &lt;against&gt; time</title>"), std::string::npos);
  EXPECT_NE(svg.find("<desc>SE ratio (%) against wall time (s)\n"), std::string::npos);
  for (std::size_t i = 0; i < plot.runs().size(); ++i) {
    std::string escaped = plot.legendText(i);
    for (std::size_t p = escaped.find('&'); p != std::string::npos; p = escaped.find('&', p + 1))
      escaped.replace(p, 1, "&amp;");
    EXPECT_NE(svg.find("\n" + escaped + "\n"), std::string::npos) << escaped;
  }

  // Each curve is one path in its run's colour, with a vertex per sample at the frame's
  // coordinates; the other path of that colour and width is its legend sample.
  const ErrorTimePlot::Frame f = plot.frame(960, 600);
  const std::vector<SvgPath> paths = svgPaths(svg);
  for (std::size_t i = 0; i < 2; ++i) {
    std::vector<SvgPath> lines;
    for (const SvgPath& p : paths)
      if (sameColour(p.stroke, ErrorTimePlot::colour(i)) && !p.fill && p.strokeWidth == 1.8)
        lines.push_back(p);
    ASSERT_EQ(lines.size(), 2u) << "run " << i;
    const auto& curve = plot.runs()[i].curve;
    ASSERT_EQ(lines[0].vertices.size(), curve.size()) << "run " << i;
    for (std::size_t k = 0; k < curve.size(); ++k) {
      EXPECT_NEAR(lines[0].vertices[k].first, f.x(curve[k].t), 0.01);
      EXPECT_NEAR(lines[0].vertices[k].second, f.y(curve[k].seRatioPercent), 0.01);
    }
    const double row = f.legendTop + (double(i) + 0.5) * f.legendLineHeight;
    ASSERT_EQ(lines[1].vertices.size(), 2u);
    EXPECT_NEAR(lines[1].vertices[0].second, row, 0.01);
    EXPECT_NEAR(lines[1].vertices[1].second, row, 0.01);
  }
  // The point run: a square in the third colour outlined in black centred on the point, and
  // its legend sample.
  std::vector<SvgPoint> markers;
  for (const SvgPath& p : paths)
    if (sameColour(p.fill, ErrorTimePlot::colour(2)) && sameColour(p.stroke, kBlack))
      markers.push_back(p.centre());
  ASSERT_EQ(markers.size(), 2u);
  EXPECT_NEAR(markers[0].first, f.x(5.0), 0.01);
  EXPECT_NEAR(markers[0].second, f.y(2.0), 0.01);

  // Text: the title centred above the plot area, each legend row beside its sample, and the
  // labelled ticks of the error axis to the left of the frame.
  const std::vector<SvgPoint> glyphs = svgGlyphOrigins(svg);
  const double fs = f.fontSize;
  EXPECT_TRUE(std::any_of(glyphs.begin(), glyphs.end(), [&](const SvgPoint& g) {
    return std::abs(g.second - (f.top - fs)) < 0.01 && g.first < 480 && g.first > 200;
  }));
  for (std::size_t i = 0; i < plot.runs().size(); ++i)
    EXPECT_TRUE(glyphNear(glyphs, f.left + 3.2 * fs,
                          f.legendTop + (double(i) + 0.5) * f.legendLineHeight + 0.35 * fs, 0.01))
        << "legend row " << i;
  for (const PlotTick& t : f.error.ticks) {
    if (t.label.empty()) continue;
    EXPECT_TRUE(std::any_of(glyphs.begin(), glyphs.end(), [&](const SvgPoint& g) {
      return std::abs(g.second - (f.y(t.value) + 0.35 * fs)) < 0.01 && g.first < f.left;
    })) << t.label;
  }
}

TEST_F(ErrorTimePlotFiles, PngHasTheRequestedSizeAndInkAlongTheCurves) {
  const ErrorTimePlot plot = sampleplot();
  const int W = 800, H = 500;
  const std::string png = path("plot.png");
  plot.write(png, W, H);
  auto in = OIIO::ImageInput::open(png);
  ASSERT_TRUE(in) << OIIO::geterror();
  ASSERT_EQ(in->spec().width, W);
  ASSERT_EQ(in->spec().height, H);
  const int channels = in->spec().nchannels;
  ASSERT_GE(channels, 3);
  std::vector<float> px(std::size_t(W) * H * channels);
  ASSERT_TRUE(in->read_image(0, 0, 0, channels, OIIO::TypeDesc::FLOAT, px.data()));
  auto rgb = [&](int x, int y) {
    const float* p = &px[(std::size_t(y) * W + x) * channels];
    return std::array<float, 3>{p[0], p[1], p[2]};
  };
  // The pixel within 2 px of (x, y) that is least like the white background.
  auto inkiest = [&](double x, double y) {
    std::array<float, 3> best = {1, 1, 1};
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        const auto c = rgb(int(std::lround(x)) + dx, int(std::lround(y)) + dy);
        if (c[0] + c[1] + c[2] < best[0] + best[1] + best[2]) best = c;
      }
    return best;
  };
  const ErrorTimePlot::Frame f = plot.frame(W, H);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& curve = plot.runs()[i].curve;
    const std::array<float, 3> want = ErrorTimePlot::colour(i);
    for (std::size_t k = 1; k < curve.size(); ++k) {
      // Midway along each segment (on the log axis: the geometric mean of the errors).
      const double x = (f.x(curve[k - 1].t) + f.x(curve[k].t)) / 2;
      const double y = (f.y(curve[k - 1].seRatioPercent) + f.y(curve[k].seRatioPercent)) / 2;
      const auto c = inkiest(x, y);
      EXPECT_LT(c[0] + c[1] + c[2], 2.4f) << "run " << i << " segment " << k;
      // The run's colour, not grey: its strongest channel stands out the same way.
      const int strongest = int(std::max_element(want.begin(), want.end()) - want.begin());
      const int weakest = int(std::min_element(want.begin(), want.end()) - want.begin());
      EXPECT_GT(c[std::size_t(strongest)], c[std::size_t(weakest)] + 0.2f)
          << "run " << i << " segment " << k;
    }
  }
  const auto marker = inkiest(f.x(5.0), f.y(2.0));
  EXPECT_LT(marker[0] + marker[1] + marker[2], 2.4f);
  // Text: dark pixels where each legend row's text and the error axis' title are drawn.
  auto darkIn = [&](double x0, double y0, double x1, double y1) {
    for (int y = int(y0); y <= int(y1); ++y)
      for (int x = int(x0); x <= int(x1); ++x) {
        const auto c = rgb(x, y);
        if (c[0] + c[1] + c[2] < 1.0f) return true;
      }
    return false;
  };
  const double fs = f.fontSize;
  for (std::size_t i = 0; i < plot.runs().size(); ++i) {
    const double baseline = f.legendTop + (double(i) + 0.5) * f.legendLineHeight + 0.35 * fs;
    EXPECT_TRUE(darkIn(f.left + 3.2 * fs, baseline - 0.8 * fs, f.left + 8 * fs, baseline))
        << "legend row " << i;
  }
  EXPECT_TRUE(
      darkIn(0.5 * fs, (f.top + f.bottom) / 2 - 2 * fs, 1.4 * fs, (f.top + f.bottom) / 2 + 2 * fs));
  // No curve comes near the top right of the plot area: background there.
  const auto empty = rgb(int(f.right) - 20, int(f.top) + 20);
  EXPECT_GT(empty[0] + empty[1] + empty[2], 2.9f);
}

TEST_F(ErrorTimePlotFiles, SvgFileEqualsTheString) {
  const ErrorTimePlot plot = sampleplot();
  const std::string out = path("plot.svg");
  plot.write(out, 640, 400);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // Cairo numbers the surfaces of a process in turn ("surface1", "surface2", ...): the two
  // drawings differ in that name only.
  const std::regex surface("id=\"surface[0-9]+\"");
  EXPECT_EQ(std::regex_replace(text, surface, "id=\"surface\""),
            std::regex_replace(plot.svg(640, 400), surface, "id=\"surface\""));
  EXPECT_NE(text.find("<svg xmlns=\"http://www.w3.org/2000/svg\""), std::string::npos);
}

}  // namespace
}  // namespace lobe::metrics

namespace {

// A hierarchical trace runs through the levels; the curve keeps the finest one.
TEST(ErrorTimePlotLevels, OnlyTheFinestLevelsSamplesAreDrawn) {
  nlohmann::json report = {{"se_ratio_percent", 8.0}, {"fit_seconds", 12.0}};
  report["trace"] = nlohmann::json::array({{{"t", 0.0}, {"se_ratio_percent", 2.0}, {"level", 0}},
                                           {{"t", 1.0}, {"se_ratio_percent", 140.0}, {"level", 1}},
                                           {{"t", 5.0}, {"se_ratio_percent", 20.0}, {"level", 2}},
                                           {{"t", 11.0}, {"se_ratio_percent", 8.5}, {"level", 2}}});
  const lobe::metrics::PlotRun run =
      lobe::metrics::ErrorTimePlot::runFromReport(report, "levels.json");
  ASSERT_EQ(run.curve.size(), 2u);
  EXPECT_DOUBLE_EQ(run.curve[0].t, 5.0);
  EXPECT_DOUBLE_EQ(run.curve[1].seRatioPercent, 8.5);
}

// The coarser levels' last samples are their end points, labelled by size where the
// report's `levels` gives it, and the SVG draws one marker per end point.
TEST(ErrorTimePlotLevels, CoarseLevelsEndPointsAreKeptAndDrawn) {
  nlohmann::json report = {{"se_ratio_percent", 8.0}, {"fit_seconds", 12.0}};
  report["levels"] = nlohmann::json::array(
      {{{"level", 0}, {"width", 1}, {"height", 1}}, {{"level", 1}, {"width", 2}, {"height", 2}}});
  report["trace"] = nlohmann::json::array({{{"t", 0.0}, {"se_ratio_percent", 50.0}, {"level", 0}},
                                           {{"t", 0.5}, {"se_ratio_percent", 0.4}, {"level", 0}},
                                           {{"t", 1.0}, {"se_ratio_percent", 140.0}, {"level", 1}},
                                           {{"t", 3.0}, {"se_ratio_percent", 0.3}, {"level", 1}},
                                           {{"t", 4.0}, {"se_ratio_percent", 90.0}, {"level", 2}},
                                           {{"t", 5.0}, {"se_ratio_percent", 20.0}, {"level", 2}},
                                           {{"t", 11.0}, {"se_ratio_percent", 8.5}, {"level", 2}}});
  report["levels"].push_back({{"level", 2}, {"width", 4}, {"height", 4}});
  const lobe::metrics::PlotRun run =
      lobe::metrics::ErrorTimePlot::runFromReport(report, "levels.json");
  ASSERT_EQ(run.levelEnds.size(), 2u);
  EXPECT_DOUBLE_EQ(run.levelEnds[0].t, 0.5);
  EXPECT_DOUBLE_EQ(run.levelEnds[0].seRatioPercent, 0.4);
  EXPECT_EQ(run.levelEnds[0].label, "1x1");
  EXPECT_DOUBLE_EQ(run.levelEnds[1].t, 3.0);
  EXPECT_EQ(run.levelEnds[1].label, "2x2");
  const lobe::metrics::ErrorTimePlot plot({run}, "");
  EXPECT_LE(plot.errorAxis().lo, 0.3) << "the error axis reaches the lowest end point";
  // Each end point: a white disc ringed in the run's colour, its label above to the right.
  const std::string svg = plot.svg(640, 400);
  const lobe::metrics::ErrorTimePlot::Frame f = plot.frame(640, 400);
  std::vector<lobe::testing::SvgPoint> rings;
  for (const lobe::testing::SvgPath& p : lobe::testing::svgPaths(svg))
    if (lobe::testing::sameColour(p.fill, std::array<float, 3>{1, 1, 1}) &&
        lobe::testing::sameColour(p.stroke, lobe::metrics::ErrorTimePlot::colour(0)))
      rings.push_back(p.centre());
  ASSERT_EQ(rings.size(), 2u);
  const std::vector<lobe::testing::SvgPoint> glyphs = lobe::testing::svgGlyphOrigins(svg);
  for (std::size_t k = 0; k < 2; ++k) {
    const lobe::metrics::PlotLevelEnd& e = run.levelEnds[k];
    EXPECT_NEAR(rings[k].first, f.x(e.t), 0.01);
    EXPECT_NEAR(rings[k].second, f.y(e.seRatioPercent), 0.01);
    EXPECT_TRUE(std::any_of(glyphs.begin(), glyphs.end(), [&](const lobe::testing::SvgPoint& g) {
      return std::abs(g.first - (f.x(e.t) + 0.4 * f.fontSize)) < 0.01 &&
             std::abs(g.second - (f.y(e.seRatioPercent) - 0.4 * f.fontSize)) < 0.01;
    })) << e.label;
  }
}

}  // namespace

namespace {

// The best so far steps down at each new low and is flat in between; the SVG draws it dashed,
// thinner than the curve, in the run's colour, at the frame's coordinates.
TEST(ErrorTimePlotBest, BestSoFarNeverRisesAndIsDrawnDashed) {
  using lobe::metrics::PlotPoint;
  const std::vector<PlotPoint> curve = {{0, 50}, {1, 20}, {2, 30}, {3, 10},
                                        {4, 12}, {5, 10}, {6, 8},  {7, 9}};
  const std::vector<PlotPoint> best = lobe::metrics::bestSoFar(curve);
  const std::vector<std::pair<double, double>> want = {{0, 50}, {1, 50}, {1, 20}, {3, 20},
                                                       {3, 10}, {6, 10}, {6, 8},  {7, 8}};
  ASSERT_EQ(best.size(), want.size());
  for (std::size_t k = 0; k < best.size(); ++k) {
    EXPECT_DOUBLE_EQ(best[k].t, want[k].first) << k;
    EXPECT_DOUBLE_EQ(best[k].seRatioPercent, want[k].second) << k;
    if (k > 0) {
      EXPECT_LE(best[k].seRatioPercent, best[k - 1].seRatioPercent) << "never rises";
      EXPECT_GE(best[k].t, best[k - 1].t);
    }
  }
  for (const PlotPoint& q : curve) {  // at or below every sample: the staircase's value at q.t
    double at = best.front().seRatioPercent;
    for (const PlotPoint& b : best)
      if (b.t <= q.t) at = b.seRatioPercent;
    EXPECT_LE(at, q.seRatioPercent) << "t = " << q.t;
  }
  EXPECT_TRUE(lobe::metrics::bestSoFar({}).empty());

  nlohmann::json report = {{"se_ratio_percent", 9.0}, {"fit_seconds", 7.0}};
  report["trace"] = nlohmann::json::array();
  for (const PlotPoint& q : curve)
    report["trace"].push_back({{"t", q.t}, {"se_ratio_percent", q.seRatioPercent}});
  const lobe::metrics::ErrorTimePlot plot(
      {lobe::metrics::ErrorTimePlot::runFromReport(report, "r")});
  const std::string svg = plot.svg(640, 400);
  const lobe::metrics::ErrorTimePlot::Frame f = plot.frame(640, 400);
  std::vector<lobe::testing::SvgPath> lines;
  for (const lobe::testing::SvgPath& p : lobe::testing::svgPaths(svg))
    if (lobe::testing::sameColour(p.stroke, lobe::metrics::ErrorTimePlot::colour(0)) && !p.fill &&
        p.strokeWidth == 1.2)
      lines.push_back(p);
  ASSERT_EQ(lines.size(), 1u);
  ASSERT_EQ(lines[0].vertices.size(), best.size());
  for (std::size_t k = 0; k < best.size(); ++k) {
    EXPECT_NEAR(lines[0].vertices[k].first, f.x(best[k].t), 0.01);
    EXPECT_NEAR(lines[0].vertices[k].second, f.y(best[k].seRatioPercent), 0.01);
  }
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);
}

}  // namespace
