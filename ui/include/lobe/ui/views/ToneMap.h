#pragma once
// Linear ABRDF values to display colours, the same way in every view: scale by
// 2^exposure (stops), clamp below at 0, raise to 1 / gamma, quantise to 8 bits.
// A difference image shows |rho - rho^| times the document's gain N (the
// paper's Fig. 2, "difference x N") through the same curve.

#include <Eigen/Core>
#include <QColor>
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "lobe/ui/StudioDocument.h"

namespace lobe::ui {

struct ToneMap {
  double exposureStops = 0.0;
  double gamma = 2.2;

  static ToneMap of(const StudioDocument& document) {
    return {document.exposure(), document.gamma()};
  }

  std::uint8_t channel(double v) const {
    const double scaled = std::max(0.0, v * std::exp2(exposureStops));
    const double encoded = std::pow(scaled, 1.0 / gamma);
    return std::uint8_t(std::clamp(std::lround(encoded * 255.0), 0L, 255L));
  }
  QRgb rgb(const Eigen::Vector3d& v) const {
    return qRgb(channel(v[0]), channel(v[1]), channel(v[2]));
  }
};

// |rho - rho^| scaled by the difference gain: what a difference view shows.
inline Eigen::Vector3d differenceShown(const Eigen::Vector3d& raw, const Eigen::Vector3d& fitted,
                                       double gain) {
  return (raw - fitted).cwiseAbs() * gain;
}

}  // namespace lobe::ui
