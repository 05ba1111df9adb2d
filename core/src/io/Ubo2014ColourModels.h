#pragma once
// The colour models of the Bonn UBO2014 `.btf` format (docs/FORMATS.md 7),
// undone per RGB triple as btflib's undecorrelate does (the choices are listed
// at the top of Ubo2014Reader.cpp). Inline, so that the decoding loops that
// withUndo compiles per model inline the model too.

#include <array>
#include <cmath>
#include <cstdint>

namespace lobe::io::ubo2014 {

// btflib's drr_eps: the offset added before taking logarithms.
constexpr float kEps = 1e-5f;

struct ColourModel {
  std::int32_t model = 0;
  std::array<float, 3> mean{};
  std::array<float, 9> matrix{};  // row major
};

inline bool supportedColourModel(std::int32_t m) {
  return (m >= 0 && m <= 4) || (m >= 9 && m <= 12);
}

inline void yuvToRgb(float* v) {
  const float y = v[0], u = v[1], w = v[2];
  v[0] = y + 1.13983f * w;
  v[1] = y - 0.39465f * u - 0.5806f * w;
  v[2] = y + 2.03211f * u;
}

// CIE L*a*b* -> XYZ (D65 white) -> linear sRGB (IEC 61966-2-1).
inline void labToLinearRgb(float* v) {
  constexpr double delta = 6.0 / 29.0;
  auto finv = [](double t) { return t > delta ? t * t * t : 3 * delta * delta * (t - 4.0 / 29.0); };
  const double fy = (v[0] + 16.0) / 116.0;
  const double x = 0.95047 * finv(fy + v[1] / 500.0);
  const double y = 1.00000 * finv(fy);
  const double z = 1.08883 * finv(fy - v[2] / 200.0);
  v[0] = float(3.2404542 * x - 1.5371385 * y - 0.4985314 * z);
  v[1] = float(-0.9692660 * x + 1.8760108 * y + 0.0415560 * z);
  v[2] = float(0.0556434 * x - 0.2040259 * y + 1.0572252 * z);
}

// Calls body(undo) with undo(float* rgb) the inverse of the colour model on
// one triple, in place: the model is chosen once per call, outside the
// per-sample loops, and each body is compiled per model.
template <class Body>
void withUndo(const ColourModel& cm, Body&& body) {
  switch (cm.model) {
    case 1:
      body([](float* v) { yuvToRgb(v); });
      break;
    case 2:
      body([](float* v) { labToLinearRgb(v); });
      break;
    case 3:
      body([M = cm.matrix, mean = cm.mean](float* v) {
        const float a = v[0], b = v[1], c = v[2];
        for (int j = 0; j < 3; ++j) v[j] = a * M[j] + b * M[3 + j] + c * M[6 + j] + mean[j];
      });
      break;
    case 4:
      body([](float* v) {
        const float y = v[0], co = v[1], cg = v[2];
        v[0] = y + co - cg;
        v[1] = y + cg;
        v[2] = y - co - cg;
      });
      break;
    case 9:
      body([](float* v) {
        v[0] = std::exp(v[0]) - kEps;
        yuvToRgb(v);
      });
      break;
    case 10:
      // btflib: sign(c) exp(|c| + log eps), so |U|, |V| >= eps.
      body([](float* v) {
        v[0] = std::exp(v[0]) - kEps;
        v[1] = std::copysign(kEps * std::exp(std::abs(v[1])), v[1]);
        v[2] = std::copysign(kEps * std::exp(std::abs(v[2])), v[2]);
        yuvToRgb(v);
      });
      break;
    case 11:
      body([](float* v) {
        v[0] = std::exp(v[0]) - kEps;
        v[1] *= v[0] + kEps;
        v[2] *= v[0] + kEps;
        yuvToRgb(v);
      });
      break;
    case 12:
      body([](float* v) {
        for (int j = 0; j < 3; ++j) v[j] = std::exp(v[j]) - kEps;
      });
      break;
    default:  // 0 RGB; other models are refused when the file is opened
      body([](float*) {});
      break;
  }
}

}  // namespace lobe::io::ubo2014
