// The export's PBR fallback (core/include/lobe/export/PbrFallback.h): data made from
// glTF's metallic-roughness BRDF with known parameters on the UBO2003 sampling, and
// the per-texel fit brings them back, to the precision its 8-bit textures hold.

#include <gtest/gtest.h>

#include <cmath>

#include "lobe/btf/Sampling.h"
#include "lobe/export/PbrFallback.h"

namespace {

using lobe::Sampling;
using lobe::exports::PbrTexel;

PbrTexel texel(double r, double g, double b, double metallic, double roughness, double tiltDeg,
               double azimuthDeg) {
  PbrTexel p;
  p.baseColour[0] = float(r), p.baseColour[1] = float(g), p.baseColour[2] = float(b);
  p.metallic = float(metallic);
  p.roughness = float(roughness);
  const double t = tiltDeg * M_PI / 180.0, a = azimuthDeg * M_PI / 180.0;
  p.normal[0] = float(std::sin(t) * std::cos(a));
  p.normal[1] = float(std::sin(t) * std::sin(a));
  p.normal[2] = float(std::cos(t));
  return p;
}

Eigen::MatrixXd reflectance(const PbrTexel& p, const Sampling& S) {
  Eigen::MatrixXd y(S.pairCount(), 3);
  for (int k = 0; k < S.pairCount(); ++k) {
    double rgb[3];
    lobe::exports::pbrReflectance(p, S.light(k).w, S.view(k).w, rgb);
    for (int c = 0; c < 3; ++c) y(k, c) = rgb[c];
  }
  return y;
}

TEST(PbrFallback, TheFitRecoversKnownParametersOfTheGltfBrdf) {
  const Sampling S = Sampling::ubo2003();
  const lobe::exports::PbrSearchPairs pairs(S);
  // A rough tilted dielectric and a smoother metal: parameters on the search's grids.
  for (const PbrTexel& truth :
       {texel(0.6, 0.4, 0.2, 0.0, 0.5, 12.0, 90.0), texel(0.9, 0.7, 0.5, 1.0, 0.3, 0.0, 0.0)}) {
    SCOPED_TRACE(truth.metallic);
    const Eigen::MatrixXd y = reflectance(truth, S);
    const PbrTexel fit = lobe::exports::fitPbrTexel(pairs, y);
    EXPECT_NEAR(fit.roughness, truth.roughness, 0.03);
    EXPECT_NEAR(fit.metallic, truth.metallic, 0.01);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(fit.baseColour[c], truth.baseColour[c], 0.02) << c;
    double cosAngle = 0.0;
    for (int i = 0; i < 3; ++i) cosAngle += double(fit.normal[i]) * double(truth.normal[i]);
    EXPECT_LT(std::acos(std::min(1.0, cosAngle)) * 180.0 / M_PI, 2.0);
    const Eigen::MatrixXd e = reflectance(fit, S) - y;
    EXPECT_LT(100.0 * e.squaredNorm() / y.squaredNorm(), 0.5);  // SE ratio, percent
  }
}

}  // namespace
