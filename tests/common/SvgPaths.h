#pragma once
// Reads back what Cairo's SVG surface wrote, for tests that check a drawing: each <path> with its
// stroke and fill colours, stroke width and vertices, and the position of each glyph of text.

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace lobe::testing {

using SvgPoint = std::pair<double, double>;

struct SvgPath {
  std::optional<std::array<double, 3>> stroke, fill;  // components in [0, 1]; none: not painted
  double strokeWidth = 0;
  std::vector<SvgPoint> vertices;  // the end points of its M, L and C commands, in order

  // The middle of the vertices' bounding box.
  SvgPoint centre() const {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& [x, y] : vertices)
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    return {(x0 + x1) / 2, (y0 + y1) / 2};
  }
};

// Cairo writes colours as "rgb(12.156863%,46.666667%,70.588235%)".
inline std::optional<std::array<double, 3>> svgColour(const std::string& style,
                                                      const std::string& property) {
  const std::regex colour("(^|;)" + property + ":rgb\\(([0-9.]+)%,([0-9.]+)%,([0-9.]+)%\\)");
  std::smatch m;
  if (!std::regex_search(style, m, colour)) return std::nullopt;
  return std::array<double, 3>{std::stod(m[2]) / 100, std::stod(m[3]) / 100, std::stod(m[4]) / 100};
}

inline std::vector<SvgPath> svgPaths(const std::string& svg) {
  std::vector<SvgPath> paths;
  const std::regex element("<path style=\"([^\"]*)\" d=\"([^\"]*)\"");
  const std::regex width("(^|;)stroke-width:([0-9.]+)");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), element);
       it != std::sregex_iterator(); ++it) {
    SvgPath p;
    const std::string style = (*it)[1];
    p.stroke = svgColour(style, "stroke");
    p.fill = svgColour(style, "fill");
    std::smatch m;
    if (std::regex_search(style, m, width)) p.strokeWidth = std::stod(m[2]);
    std::istringstream d((*it)[2]);
    std::string word;
    char command = 0;
    while (d >> word) {
      if (std::isalpha(static_cast<unsigned char>(word[0]))) {
        command = word[0];
        continue;
      }
      double x = std::stod(word), y = 0;
      if (command == 'C') d >> y >> y >> y >> x;  // a Bezier curve's control points, then its end
      if (!(d >> y)) break;
      p.vertices.emplace_back(x, y);
    }
    paths.push_back(p);
  }
  return paths;
}

// Whether `c` is the colour `want` (components in [0, 1]) as Cairo wrote it.
template <typename Colour>
bool sameColour(const std::optional<std::array<double, 3>>& c, const Colour& want) {
  if (!c) return false;
  for (std::size_t k = 0; k < 3; ++k)
    if (std::abs((*c)[k] - double(want[k])) > 0.005) return false;
  return true;
}

// Where each glyph of the drawing's text is: Cairo draws one as a <use> of its outline, at the
// glyph's origin on the baseline.
inline std::vector<SvgPoint> svgGlyphOrigins(const std::string& svg) {
  std::vector<SvgPoint> origins;
  const std::regex use("<use xlink:href=\"#glyph[^\"]*\" x=\"([-0-9.]+)\" y=\"([-0-9.]+)\"");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), use); it != std::sregex_iterator();
       ++it)
    origins.emplace_back(std::stod((*it)[1]), std::stod((*it)[2]));
  return origins;
}

}  // namespace lobe::testing
