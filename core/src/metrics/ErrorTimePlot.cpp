// The model of an ErrorTimePlot: runs read from reports, the axes, the pixel frame, legend rows
// and colours. ErrorTimePlotDrawing.cpp draws it.

#include "lobe/metrics/ErrorTimePlot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include "lobe/util/Error.h"

namespace lobe::metrics {
namespace {

using nlohmann::json;

// Curves whose durations differ this much (longest / shortest) get a log time axis: on a linear
// one the shortest run would be squeezed into the first 3 % of the width.
constexpr double kLogTimeSpan = 30.0;
// A log time axis starts this factor below the shortest run; samples before that (a trace's
// first one is at t ~ 0) sit on the axis' left edge instead of adding empty decades.
constexpr double kLogTimeLead = 100.0;

std::string format(const char* spec, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, spec, value);
  return buf;
}

// Tick labels: up to 6 significant digits, no trailing zeros ("0.3", "1000", "1e-05").
std::string tickLabel(double value) {
  return format("%.6g", value);
}

// 1, 2 or 5 times a power of ten, the smallest not below `raw` (Heckbert's nice numbers).
double niceStep(double raw) {
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / decade;
  return (f <= 1.0 ? 1.0 : f <= 2.0 ? 2.0 : f <= 5.0 ? 5.0 : 10.0) * decade;
}

PlotAxis linearAxis(std::string title, double lo, double hi) {
  PlotAxis axis;
  axis.title = std::move(title);
  lo = std::min(lo, 0.0);  // times start at 0: the axis shows the whole run
  if (!(hi > lo)) hi = lo + 1.0;
  const double step = niceStep((hi - lo) / 5.0);
  // The 1e-9 steps absorb rounding in the divisions, so a maximum on a tick is not pushed a
  // whole step further.
  axis.lo = std::floor(lo / step + 1e-9) * step;
  axis.hi = std::ceil(hi / step - 1e-9) * step;
  for (int k = 0;; ++k) {
    double v = axis.lo + k * step;
    if (v > axis.hi + 1e-9 * step) break;
    if (std::fabs(v) < 1e-9 * step) v = 0.0;  // print "0", not "-1.4e-17"
    axis.ticks.push_back({v, tickLabel(v)});
  }
  return axis;
}

// Decades from 10^floor(log10 lo) to 10^ceil(log10 hi), each labelled, with unlabelled ticks at
// 2..9 times each decade; a single decade also labels 2 and 5, so the axis is not bare.
PlotAxis logAxis(std::string title, double lo, double hi) {
  PlotAxis axis;
  axis.title = std::move(title);
  axis.logarithmic = true;
  // The 1e-12 keeps exact powers of ten (log10 rounds them to integers) from adding a decade.
  const int a = int(std::floor(std::log10(lo) + 1e-12));
  int b = int(std::ceil(std::log10(hi) - 1e-12));
  if (b <= a) b = a + 1;
  axis.lo = std::pow(10.0, a);
  axis.hi = std::pow(10.0, b);
  for (int e = a; e <= b; ++e) {
    const double decade = std::pow(10.0, e);
    axis.ticks.push_back({decade, tickLabel(decade)});
    if (e == b) break;
    for (int m = 2; m <= 9; ++m)
      axis.ticks.push_back(
          {m * decade, (b - a == 1 && (m == 2 || m == 5)) ? tickLabel(m * decade) : ""});
  }
  return axis;
}

double numberAt(const json& object, const std::string& key, const std::string& file,
                const std::string& name) {
  const json& v = object.at(key);
  if (!v.is_number())
    throw lobe::InputError(file + ": '" + name + "' is not a number (" + v.dump() + ")");
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw lobe::InputError(file + ": '" + name + "' is not finite");
  return x;
}

void requirePositiveSe(double se, const std::string& file, const std::string& name) {
  if (!(se > 0.0))
    throw lobe::InputError(file + ": '" + name + "' is " + tickLabel(se) +
                           ", but the error axis is logarithmic and needs values > 0");
}

void requireTime(double t, const std::string& file, const std::string& name) {
  if (t < 0.0) throw lobe::InputError(file + ": '" + name + "' is negative (" + tickLabel(t) + ")");
}

// "opt.json J=8 Np=3 optimized cpu" for a fit, "pca.json pca" for a baseline point.
std::string defaultLabel(const json& report, const std::string& file) {
  std::string name = file.substr(0, file.find("#/"));
  name = std::filesystem::path(name).filename().string();
  auto add = [&](const char* key, const std::string& prefix) {
    if (!report.contains(key)) return;
    const json& v = report[key];
    name += " " + prefix + (v.is_string() ? v.get<std::string>() : v.dump());
  };
  add("method", "");
  add("lobes", "J=");
  add("variates", "Np=");
  add("parameterization", "");
  add("backend", "");
  return name;
}

}  // namespace

double PlotAxis::fraction(double value) const {
  if (logarithmic) {
    if (!(value > 0.0)) return 0.0;
    return (std::log10(value) - std::log10(lo)) / (std::log10(hi) - std::log10(lo));
  }
  return (value - lo) / (hi - lo);
}

double ErrorTimePlot::Frame::x(double t) const {
  return left + std::clamp(time.fraction(t), 0.0, 1.0) * (right - left);
}

double ErrorTimePlot::Frame::y(double se) const {
  return bottom - std::clamp(error.fraction(se), 0.0, 1.0) * (bottom - top);
}

namespace {

// "WxH" of level `level` from the report's `levels` (written by `lobe fit`), else "level N".
std::string levelLabel(const json& report, int level) {
  if (report.contains("levels") && report["levels"].is_array())
    for (const json& l : report["levels"])
      if (l.is_object() && l.value("level", -1) == level && l.contains("width") &&
          l.contains("height") && l["width"].is_number_integer() && l["height"].is_number_integer())
        return std::to_string(l["width"].get<int>()) + "x" + std::to_string(l["height"].get<int>());
  return "level " + std::to_string(level);
}

}  // namespace

PlotRun ErrorTimePlot::runFromReport(const json& report, const std::string& file) {
  if (!report.is_object()) throw lobe::InputError(file + ": a report must be a JSON object");
  PlotRun run;
  run.file = file;
  if (report.contains("trace")) {
    const json& trace = report["trace"];
    if (!trace.is_array()) throw lobe::InputError(file + ": 'trace' is not a list");
    if (trace.empty()) throw lobe::InputError(file + ": 'trace' is empty");
    // A hierarchical fit's trace runs through its levels, each with its own data (the
    // coarse levels' errors are of averaged texels). Only the finest level's error is
    // the error of the result, so the curve is that level's samples: it starts when
    // the finest level does, which charges the coarse levels' time to it.
    int finest = -1;
    for (const json& sample : trace)
      if (sample.is_object() && sample.contains("level") && sample["level"].is_number_integer())
        finest = std::max(finest, sample["level"].get<int>());
    for (std::size_t i = 0; i < trace.size(); ++i) {
      const std::string where = "trace[" + std::to_string(i) + "]";
      const json& sample = trace[i];
      if (finest >= 0 && sample.is_object() && sample.contains("level") &&
          sample["level"].is_number_integer() && sample["level"].get<int>() != finest) {
        // A coarser level's last sample is its end point.
        const int level = sample["level"].get<int>();
        const bool last = i + 1 == trace.size() || !trace[i + 1].is_object() ||
                          trace[i + 1].value("level", level) != level;
        if (last && sample.contains("t") && sample.contains("se_ratio_percent")) {
          PlotLevelEnd e;
          e.t = numberAt(sample, "t", file, where + ".t");
          e.seRatioPercent =
              numberAt(sample, "se_ratio_percent", file, where + ".se_ratio_percent");
          requireTime(e.t, file, where + ".t");
          e.label = levelLabel(report, level);
          if (e.seRatioPercent > 0.0) run.levelEnds.push_back(e);
        }
        continue;
      }
      if (!sample.is_object() || !sample.contains("t") || !sample.contains("se_ratio_percent"))
        throw lobe::InputError(file + ": '" + where + "' needs 't' and 'se_ratio_percent'");
      PlotPoint p;
      p.t = numberAt(sample, "t", file, where + ".t");
      p.seRatioPercent = numberAt(sample, "se_ratio_percent", file, where + ".se_ratio_percent");
      requireTime(p.t, file, where + ".t");
      requirePositiveSe(p.seRatioPercent, file, where + ".se_ratio_percent");
      run.curve.push_back(p);
    }
    run.seRatioPercent = report.contains("se_ratio_percent")
                             ? numberAt(report, "se_ratio_percent", file, "se_ratio_percent")
                             : run.curve.back().seRatioPercent;
    run.seconds = report.contains("fit_seconds")
                      ? numberAt(report, "fit_seconds", file, "fit_seconds")
                      : run.curve.back().t;
  } else if (report.contains("se_ratio_percent")) {
    if (!report.contains("fit_seconds"))
      throw lobe::InputError(file + ": has 'se_ratio_percent' but no 'fit_seconds' (a report " +
                             "without 'trace' is one point and needs both)");
    run.isPoint = true;
    run.seRatioPercent = numberAt(report, "se_ratio_percent", file, "se_ratio_percent");
    run.seconds = numberAt(report, "fit_seconds", file, "fit_seconds");
    requirePositiveSe(run.seRatioPercent, file, "se_ratio_percent");
    requireTime(run.seconds, file, "fit_seconds");
    run.curve = {{run.seconds, run.seRatioPercent}};
  } else {
    throw lobe::InputError(file + ": has neither 'trace' nor 'se_ratio_percent'");
  }
  if (report.contains("compression_ratio")) {
    const double r = numberAt(report, "compression_ratio", file, "compression_ratio");
    if (r > 0.0) run.compressionRatio = r;  // 0 means "undefined" (Metrics.h)
  }
  run.label = defaultLabel(report, file);
  return run;
}

ErrorTimePlot ErrorTimePlot::fromFiles(const std::vector<std::string>& paths,
                                       const std::vector<std::string>& labels,
                                       const std::string& title) {
  if (paths.empty()) throw lobe::InputError("report: no report files given");
  if (!labels.empty() && labels.size() != paths.size())
    throw lobe::InputError("report: --labels gives " + std::to_string(labels.size()) +
                           " labels for " + std::to_string(paths.size()) + " reports");
  std::vector<PlotRun> runs;
  for (const std::string& path : paths) {
    // "FILE#/pointer" selects a member, unless a file of that very name exists.
    std::string file = path, pointer;
    const std::size_t hash = path.find("#/");
    if (hash != std::string::npos && !std::filesystem::exists(path)) {
      file = path.substr(0, hash);
      pointer = path.substr(hash + 1);
    }
    std::ifstream in(file);
    if (!in || std::filesystem::is_directory(file))
      throw lobe::InputError(file + ": cannot open report");
    json report;
    try {
      report = json::parse(in);
    } catch (const json::exception& e) {
      throw lobe::InputError(file + ": not JSON (" + e.what() + ")");
    }
    if (!pointer.empty()) {
      try {
        const json::json_pointer p(pointer);
        if (!report.contains(p)) throw lobe::InputError(file + ": has no entry '" + pointer + "'");
        report = json(report.at(p));
      } catch (const json::exception& e) {
        throw lobe::InputError(file + ": '" + pointer + "' is not a JSON pointer (" + e.what() +
                               ")");
      }
    }
    runs.push_back(runFromReport(report, path));
    if (!labels.empty()) runs.back().label = labels[runs.size() - 1];
  }
  return ErrorTimePlot(std::move(runs), title);
}

ErrorTimePlot::ErrorTimePlot(std::vector<PlotRun> runs, std::string title)
    : runs_(std::move(runs)), title_(std::move(title)) {
  const double inf = std::numeric_limits<double>::infinity();
  double tMinPositive = inf, tMax = 0.0, eMin = inf, eMax = 0.0;
  double shortest = inf, longest = 0.0;  // curve durations
  int curves = 0;
  for (const PlotRun& run : runs_) {
    double duration = 0.0;
    for (const PlotPoint& p : run.curve) {
      if (p.t > 0.0) tMinPositive = std::min(tMinPositive, p.t);
      tMax = std::max(tMax, p.t);
      duration = std::max(duration, p.t);
      eMin = std::min(eMin, p.seRatioPercent);
      eMax = std::max(eMax, p.seRatioPercent);
    }
    for (const PlotLevelEnd& e : run.levelEnds) {
      if (e.t > 0.0) tMinPositive = std::min(tMinPositive, e.t);
      eMin = std::min(eMin, e.seRatioPercent);
      eMax = std::max(eMax, e.seRatioPercent);
    }
    if (run.isPoint) continue;
    ++curves;
    shortest = std::min(shortest, duration);
    longest = std::max(longest, duration);
  }
  if (!(eMin > 0.0)) eMin = eMax = 1.0;  // no runs: an empty frame, 1..10 %
  const std::string timeTitle = "wall time (s)", errorTitle = "SE ratio (%)";
  if (curves >= 2 && shortest > 0.0 && longest >= kLogTimeSpan * shortest)
    time_ = logAxis(timeTitle, std::max(tMinPositive, shortest / kLogTimeLead), tMax);
  else
    time_ = linearAxis(timeTitle, 0.0, tMax);
  error_ = logAxis(errorTitle, eMin, eMax);
}

std::string ErrorTimePlot::legendText(std::size_t i) const {
  const PlotRun& run = runs_.at(i);
  // Three significant digits, trailing zeros kept: "14.2 %", "4.49 %", "0.592 %".
  const double se = run.seRatioPercent;
  const char* seSpec = se >= 100.0 ? "%.0f" : se >= 10.0 ? "%.1f" : se >= 1.0 ? "%.2f" : "%.3g";
  std::string text = run.label + ":  SE " + format(seSpec, se) + " %, " +
                     format(run.seconds < 10.0 ? "%.2f" : "%.1f", run.seconds) + " s";
  if (run.compressionRatio)
    text +=
        ", " + format(*run.compressionRatio < 10.0 ? "%.1f" : "%.0f", *run.compressionRatio) + ":1";
  return text;
}

std::array<float, 3> ErrorTimePlot::colour(std::size_t i) {
  // Matplotlib's "tab10": ten colours that stay distinct for most colour-vision deficiencies.
  static constexpr std::array<std::array<int, 3>, 10> kPalette = {{{31, 119, 180},
                                                                   {255, 127, 14},
                                                                   {44, 160, 44},
                                                                   {214, 39, 40},
                                                                   {148, 103, 189},
                                                                   {140, 86, 75},
                                                                   {227, 119, 194},
                                                                   {127, 127, 127},
                                                                   {188, 189, 34},
                                                                   {23, 190, 207}}};
  const auto& c = kPalette[i % kPalette.size()];
  return {c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f};
}

std::string ErrorTimePlot::colourHex(std::size_t i) {
  const std::array<float, 3> c = colour(i);
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", int(std::lround(c[0] * 255)),
                int(std::lround(c[1] * 255)), int(std::lround(c[2] * 255)));
  return buf;
}

ErrorTimePlot::Frame ErrorTimePlot::frame(int width, int height) const {
  Frame f;
  f.width = width;
  f.height = height;
  f.time = time_;
  f.error = error_;
  // Text scales with the image: 600 px tall gives 15 px, the size of a figure in a paper.
  f.fontSize = std::clamp(height / 40.0, 9.0, 20.0);
  f.legendLineHeight = 1.5 * f.fontSize;
  const double legendHeight = double(runs_.size()) * f.legendLineHeight + 0.5 * f.fontSize;
  f.left = 6.0 * f.fontSize;  // error tick labels and the rotated axis title
  f.right = width - 2.0 * f.fontSize;
  f.top = (title_.empty() ? 1.5 : 3.0) * f.fontSize;
  f.bottom = height - legendHeight - 3.5 * f.fontSize;  // time tick labels and axis title
  // A frame that would invert on a tiny image keeps a minimal plot area instead.
  f.right = std::max(f.right, f.left + 10.0);
  f.bottom = std::max(f.bottom, f.top + 10.0);
  f.legendTop = f.bottom + 3.5 * f.fontSize;
  return f;
}

std::vector<PlotPoint> bestSoFar(const std::vector<PlotPoint>& curve) {
  std::vector<PlotPoint> best;
  for (const PlotPoint& q : curve) {
    if (best.empty()) {
      best.push_back(q);
    } else if (q.seRatioPercent < best.back().seRatioPercent) {
      best.push_back({q.t, best.back().seRatioPercent});  // flat up to now, then the drop
      best.push_back(q);
    }
  }
  // Flat to the last sample.
  if (!curve.empty() && best.back().t < curve.back().t)
    best.push_back({curve.back().t, best.back().seRatioPercent});
  return best;
}

}  // namespace lobe::metrics
