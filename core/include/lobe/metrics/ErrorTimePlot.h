#pragma once
// The plot of error against run time behind `lobe report` (docs/CLI.md): one curve per fit report
// (its `trace` of (t, se_ratio_percent)), one marker per single-point report (a baseline: just
// `se_ratio_percent` and `fit_seconds`) and each curve's best so far (dashed, never rising), a
// log-scale error axis, and a legend with each run's
// final figures. The model is built once and drawn once, through Cairo, onto an SVG or a PNG
// surface, so both files show the same plot.

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace lobe::metrics {

struct PlotPoint {
  double t = 0;               // wall time, seconds
  double seRatioPercent = 0;  // > 0: the error axis is logarithmic
};

// Where a level of a hierarchical fit ended: its last trace sample, labelled by its size.
struct PlotLevelEnd {
  double t = 0, seRatioPercent = 0;
  std::string label;  // "16x16" from the report's `levels`, else "level N"
};

// One report: a fit's trace, or a single point.
struct PlotRun {
  std::string file;  // the report it came from, for messages
  std::string label;
  bool isPoint = false;          // a marker rather than a curve
  std::vector<PlotPoint> curve;  // the trace, in order; the point itself when isPoint
  // The coarser levels' end points (the curve is the finest level's), in trace order, so
  // that a plot shows where the time of a hierarchical fit went.
  std::vector<PlotLevelEnd> levelEnds;
  // Final figures for the legend: the report's top-level keys where present, else the last
  // trace sample.
  double seRatioPercent = 0;
  double seconds = 0;
  std::optional<double> compressionRatio;
};

// The best so far of a curve, as the GUI's fit chart draws it: the lowest SE ratio up to each
// time, a staircase that never rises (flat until a sample is lower, then down to it), from the
// first sample's time to the last's. The plot draws it dashed in the run's colour.
std::vector<PlotPoint> bestSoFar(const std::vector<PlotPoint>& curve);

struct PlotTick {
  double value = 0;
  std::string label;  // empty for an unlabelled (minor) tick
};

struct PlotAxis {
  std::string title;
  double lo = 0, hi = 1;  // the range shown; lo > 0 when logarithmic
  bool logarithmic = false;
  std::vector<PlotTick> ticks;  // within [lo, hi], ascending
  // Where `value` lies along the axis, 0 at lo and 1 at hi (log-spaced when logarithmic).
  double fraction(double value) const;
};

class ErrorTimePlot {
 public:
  // The pixel geometry of the drawing, for an image of width x height pixels.
  struct Frame {
    int width = 0, height = 0;
    double left = 0, top = 0, right = 0, bottom = 0;  // the plot area
    double legendTop = 0, legendLineHeight = 0;       // legend rows, below the plot area
    double fontSize = 0;
    PlotAxis time, error;
    double x(double t) const;   // pixel column of time t
    double y(double se) const;  // pixel row of SE ratio se (clamped to the axis range)
  };

  // A run from one parsed report. `file` names it in messages. Throws lobe::InputError that
  // names the file and the key when the report has neither a non-empty `trace` nor
  // `se_ratio_percent` with `fit_seconds`, or holds a non-number or a non-positive SE ratio.
  static PlotRun runFromReport(const nlohmann::json& report, const std::string& file);

  // Reads each report file; `FILE#/json/pointer` selects a member (e.g. eval.json#/baselines/1,
  // an `eval --baseline` result). `labels`, when not empty, replace the default labels, one per
  // file. Throws lobe::InputError naming the file for a missing or non-JSON file.
  static ErrorTimePlot fromFiles(const std::vector<std::string>& paths,
                                 const std::vector<std::string>& labels = {},
                                 const std::string& title = "");

  explicit ErrorTimePlot(std::vector<PlotRun> runs, std::string title = "");

  const std::vector<PlotRun>& runs() const { return runs_; }
  const std::string& title() const { return title_; }
  const PlotAxis& timeAxis() const { return time_; }
  const PlotAxis& errorAxis() const { return error_; }

  // The legend row of run i: its label and final figures.
  std::string legendText(std::size_t i) const;
  // The sRGB colour of run i, components in [0, 1], and the same as "#rrggbb".
  static std::array<float, 3> colour(std::size_t i);
  static std::string colourHex(std::size_t i);

  Frame frame(int width, int height) const;

  // The plot as SVG 1.1 written by Cairo's SVG surface, one user unit per pixel: lines and
  // markers as <path> elements, text as glyph outlines (DejaVu Sans from fonts-dejavu-core, or
  // the sans-serif font fontconfig substitutes). The title, the axis titles and the legend rows
  // are also the SVG's <title> and <desc>. Throws lobe::WorkError when Cairo fails.
  std::string svg(int width, int height) const;
  // The same drawing on a Cairo image surface, written as an 8-bit RGB PNG. Throws
  // lobe::WorkError when the file cannot be written.
  void writePng(const std::string& path, int width, int height) const;
  // svg() or writePng() by the extension of `path` (.svg or .png); lobe::InputError otherwise.
  void write(const std::string& path, int width, int height) const;

 private:
  std::vector<PlotRun> runs_;
  std::string title_;
  PlotAxis time_, error_;
};

}  // namespace lobe::metrics
