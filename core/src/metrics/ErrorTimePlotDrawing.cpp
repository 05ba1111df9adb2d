// The drawing of an ErrorTimePlot: one function draws it through Cairo onto any surface, an SVG
// surface for svg() and an image surface for writePng(), so both files show the same plot.

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>

#include "lobe/metrics/ErrorTimePlot.h"
#include "lobe/util/Error.h"

namespace lobe::metrics {
namespace {

constexpr std::array<float, 3> kBlack = {0.0f, 0.0f, 0.0f}, kWhite = {1.0f, 1.0f, 1.0f},
                               kGrid = {224 / 255.0f, 224 / 255.0f, 224 / 255.0f};
constexpr const char* kFontFamily = "DejaVu Sans";  // fontconfig substitutes a sans-serif font

struct SurfaceDeleter {
  void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
  void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

std::string escapeXml(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// The centre of the pixel that `v` falls in: a one-pixel line along a row or a column drawn there
// covers whole pixels instead of half of two.
double pixelCentre(double v) {
  return std::floor(v) + 0.5;
}

// Draws on one Cairo context in the frame's pixel coordinates.
class Painter {
 public:
  explicit Painter(cairo_t* cr) : cr_(cr) {}

  void colour(const std::array<float, 3>& c) { cairo_set_source_rgb(cr_, c[0], c[1], c[2]); }

  // A one-pixel line along a row (y0 == y1) or a column (x0 == x1).
  void hairline(double x0, double y0, double x1, double y1, const std::array<float, 3>& c) {
    if (x0 == x1) x0 = x1 = pixelCentre(x0);
    if (y0 == y1) y0 = y1 = pixelCentre(y0);
    colour(c);
    cairo_set_line_width(cr_, 1.0);
    cairo_set_line_cap(cr_, CAIRO_LINE_CAP_BUTT);
    cairo_move_to(cr_, x0, y0);
    cairo_line_to(cr_, x1, y1);
    cairo_stroke(cr_);
  }

  // dash > 0: dashes and gaps of that length.
  void polyline(const std::vector<std::pair<double, double>>& points, const std::array<float, 3>& c,
                double width, double dash = 0.0) {
    if (points.empty()) return;
    colour(c);
    cairo_set_line_width(cr_, width);
    cairo_set_line_join(cr_, CAIRO_LINE_JOIN_ROUND);
    if (dash > 0) cairo_set_dash(cr_, &dash, 1, 0.0);
    cairo_move_to(cr_, points[0].first, points[0].second);
    for (std::size_t k = 1; k < points.size(); ++k)
      cairo_line_to(cr_, points[k].first, points[k].second);
    cairo_stroke(cr_);
    cairo_set_dash(cr_, nullptr, 0, 0.0);
  }

  // The square of half-side `half` centred on (x, y), filled, with a one-pixel outline.
  void marker(double x, double y, double half, const std::array<float, 3>& fill,
              const std::array<float, 3>& outline) {
    cairo_rectangle(cr_, x - half, y - half, 2 * half, 2 * half);
    colour(fill);
    cairo_fill_preserve(cr_);
    colour(outline);
    cairo_set_line_width(cr_, 1.0);
    cairo_stroke(cr_);
  }

  void filledBox(double x0, double y0, double x1, double y1, const std::array<float, 3>& c) {
    cairo_rectangle(cr_, x0, y0, x1 - x0, y1 - y0);
    colour(c);
    cairo_fill(cr_);
  }

  void ring(double x, double y, double r, const std::array<float, 3>& fill,
            const std::array<float, 3>& outline, double width) {
    cairo_new_sub_path(cr_);
    cairo_arc(cr_, x, y, r, 0.0, 2 * std::numbers::pi);
    colour(fill);
    cairo_fill_preserve(cr_);
    colour(outline);
    cairo_set_line_width(cr_, width);
    cairo_stroke(cr_);
  }

  // The one-pixel outline of the rectangle, on pixel centres.
  void frame(double x0, double y0, double x1, double y1, const std::array<float, 3>& c) {
    x0 = pixelCentre(x0), y0 = pixelCentre(y0), x1 = pixelCentre(x1), y1 = pixelCentre(y1);
    cairo_rectangle(cr_, x0, y0, x1 - x0, y1 - y0);
    colour(c);
    cairo_set_line_width(cr_, 1.0);
    cairo_stroke(cr_);
  }

  // Black text with its baseline at y; `anchor` is where x lies along the text's advance: 0 at
  // its start, 0.5 at its middle, 1 at its end.
  void text(double x, double y, const std::string& s, double size, double anchor,
            bool bold = false) {
    if (s.empty()) return;
    cairo_select_font_face(cr_, kFontFamily, CAIRO_FONT_SLANT_NORMAL,
                           bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr_, size);
    cairo_text_extents_t extents;
    cairo_text_extents(cr_, s.c_str(), &extents);
    colour(kBlack);
    cairo_move_to(cr_, x - anchor * extents.x_advance, y);
    cairo_show_text(cr_, s.c_str());
  }

  // Text reading bottom to top, its baseline through x and centred on y.
  void verticalText(double x, double y, const std::string& s, double size) {
    cairo_save(cr_);
    cairo_translate(cr_, x, y);
    cairo_rotate(cr_, -std::numbers::pi / 2);
    text(0.0, 0.0, s, size, 0.5);
    cairo_restore(cr_);
  }

  void clip(double x0, double y0, double x1, double y1) {
    cairo_save(cr_);
    cairo_rectangle(cr_, x0, y0, x1 - x0, y1 - y0);
    cairo_clip(cr_);
  }
  void unclip() { cairo_restore(cr_); }

 private:
  cairo_t* cr_;
};

// The width of a best-so-far line (the curves' is 1.8).
constexpr double kBestWidth = 1.2;

// The whole plot, on a width x height pixel surface: white background, title, grid, ticks and
// their labels, axis titles, the frame, the curves (clipped to the plot area), their levels' end
// points and the point runs' markers on top, and the legend below.
void drawPlot(const ErrorTimePlot& plot, cairo_t* cr, int width, int height) {
  const ErrorTimePlot::Frame f = plot.frame(width, height);
  const double fs = f.fontSize;
  Painter p(cr);
  p.filledBox(0, 0, width, height, kWhite);
  p.text(width / 2.0, f.top - fs, plot.title(), 1.25 * fs, 0.5, true);

  // Grid and ticks: major (labelled) ticks get a grid line, minor ones a short mark.
  for (const PlotTick& t : f.time.ticks)
    p.hairline(f.x(t.value), f.top, f.x(t.value), f.bottom, kGrid);
  for (const PlotTick& t : f.error.ticks)
    if (!t.label.empty()) p.hairline(f.left, f.y(t.value), f.right, f.y(t.value), kGrid);
  for (const PlotTick& t : f.time.ticks) {
    p.hairline(f.x(t.value), f.bottom, f.x(t.value), f.bottom + (t.label.empty() ? 0.25 : 0.5) * fs,
               kBlack);
    p.text(f.x(t.value), f.bottom + 1.6 * fs, t.label, fs, 0.5);
  }
  for (const PlotTick& t : f.error.ticks) {
    p.hairline(f.left - (t.label.empty() ? 0.25 : 0.5) * fs, f.y(t.value), f.left, f.y(t.value),
               kBlack);
    p.text(f.left - 0.8 * fs, f.y(t.value) + 0.35 * fs, t.label, fs, 1.0);
  }
  p.text((f.left + f.right) / 2, f.bottom + 3.0 * fs, f.time.title, fs, 0.5);
  p.verticalText(1.4 * fs, (f.top + f.bottom) / 2, f.error.title, fs);
  p.frame(f.left, f.top, f.right, f.bottom, kBlack);

  const std::vector<PlotRun>& runs = plot.runs();
  p.clip(f.left, f.top, f.right, f.bottom);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const PlotRun& run = runs[i];
    if (run.isPoint) continue;
    const std::array<float, 3> c = ErrorTimePlot::colour(i);
    const auto pixels = [&](const std::vector<PlotPoint>& curve) {
      std::vector<std::pair<double, double>> points;
      for (const PlotPoint& q : curve) points.push_back({f.x(q.t), f.y(q.seRatioPercent)});
      return points;
    };
    const std::vector<std::pair<double, double>> points = pixels(run.curve);
    p.polyline(points, c, 1.8);
    // Beside it, thinner and dashed, the best so far (a new level's start read as a divergence).
    if (points.size() > 1) p.polyline(pixels(bestSoFar(run.curve)), c, kBestWidth, 0.4 * fs);
    if (points.size() == 1) {  // a one-sample trace is still visible
      const auto [x, y] = points[0];
      p.filledBox(x - 1, y - 1, x + 1, y + 1, c);
    }
  }
  p.unclip();
  // Level ends and point markers on top of every curve, whole even on the frame's edge.
  for (std::size_t i = 0; i < runs.size(); ++i)
    for (const PlotLevelEnd& e : runs[i].levelEnds) {
      const double x = f.x(e.t), y = f.y(e.seRatioPercent);
      p.ring(x, y, 0.3 * fs, kWhite, ErrorTimePlot::colour(i), 1.5);
      p.text(x + 0.4 * fs, y - 0.4 * fs, e.label, 0.75 * fs, 0.0);
    }
  const double marker = 0.4 * fs;  // half the side of a point run's square
  for (std::size_t i = 0; i < runs.size(); ++i)
    if (runs[i].isPoint)
      p.marker(f.x(runs[i].curve[0].t), f.y(runs[i].curve[0].seRatioPercent), marker,
               ErrorTimePlot::colour(i), kBlack);

  // Legend: a sample of each run's line or marker, then its label and final figures.
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const double y = f.legendTop + (double(i) + 0.5) * f.legendLineHeight;
    if (runs[i].isPoint)
      p.marker(f.left + 1.25 * fs, y, marker, ErrorTimePlot::colour(i), kBlack);
    else
      p.polyline({{f.left, y}, {f.left + 2.5 * fs, y}}, ErrorTimePlot::colour(i), 1.8);
    p.text(f.left + 3.2 * fs, y + 0.35 * fs, plot.legendText(i), fs, 0.0);
  }
}

// Draws the plot on `surface` and reports a Cairo error as a WorkError about `what`.
void drawOn(const ErrorTimePlot& plot, cairo_surface_t* surface, int width, int height,
            const std::string& what) {
  const Context cr(cairo_create(surface));
  drawPlot(plot, cr.get(), width, height);
  if (const cairo_status_t status = cairo_status(cr.get()); status != CAIRO_STATUS_SUCCESS)
    throw lobe::WorkError(what + ": cannot draw the plot (" + cairo_status_to_string(status) + ")");
}

cairo_status_t appendToString(void* closure, const unsigned char* data, unsigned int length) {
  static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
  return CAIRO_STATUS_SUCCESS;
}

// The plot's text, which the SVG draws as glyph outlines, as the <title> and <desc> that SVG
// viewers, screen readers and text searches read: the title, the axis titles and the legend rows.
std::string svgDescription(const ErrorTimePlot& plot) {
  std::string s = "\n";  // after the root element's start tag
  if (!plot.title().empty()) s += "<title>" + escapeXml(plot.title()) + "</title>\n";
  s += "<desc>" + escapeXml(plot.errorAxis().title) + " against " +
       escapeXml(plot.timeAxis().title) + "\n";
  for (std::size_t i = 0; i < plot.runs().size(); ++i) s += escapeXml(plot.legendText(i)) + "\n";
  return s + "</desc>\n";
}

}  // namespace

std::string ErrorTimePlot::svg(int width, int height) const {
  std::string text;
  {
    const Surface surface(
        cairo_svg_surface_create_for_stream(appendToString, &text, width, height));
    // Unitless width and height: SVG user units, one per pixel of the frame.
    cairo_svg_surface_set_document_unit(surface.get(), CAIRO_SVG_UNIT_USER);
    drawOn(*this, surface.get(), width, height, "SVG");
    cairo_surface_finish(surface.get());
    if (const cairo_status_t status = cairo_surface_status(surface.get());
        status != CAIRO_STATUS_SUCCESS)
      throw lobe::WorkError(std::string("SVG: cannot draw the plot (") +
                            cairo_status_to_string(status) + ")");
  }
  // The description goes first inside the root element.
  const std::size_t root = text.find("<svg");
  const std::size_t body = root == std::string::npos ? root : text.find('>', root);
  if (body == std::string::npos) throw lobe::WorkError("SVG: Cairo wrote no <svg> element");
  text.insert(body + 1, svgDescription(*this));
  return text;
}

void ErrorTimePlot::writePng(const std::string& path, int width, int height) const {
  const Surface surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height));
  drawOn(*this, surface.get(), width, height, path);
  cairo_surface_flush(surface.get());
  if (const cairo_status_t status = cairo_surface_write_to_png(surface.get(), path.c_str());
      status != CAIRO_STATUS_SUCCESS)
    throw lobe::WorkError(path + ": cannot write PNG (" + cairo_status_to_string(status) + ")");
}

void ErrorTimePlot::write(const std::string& path, int width, int height) const {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (ext == ".svg") {
    const std::string text = svg(width, height);
    std::ofstream out(path);
    if (!out || !(out << text) || !out.flush()) throw lobe::WorkError(path + ": cannot write SVG");
  } else if (ext == ".png") {
    writePng(path, width, height);
  } else {
    throw lobe::InputError(path + ": unknown plot format '" + ext + "' (use .svg or .png)");
  }
}

}  // namespace lobe::metrics
