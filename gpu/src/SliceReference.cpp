#include "lobe/gpu/SliceReference.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "lobe/model/SrbfReference.h"
#include "lobe/util/Error.h"

namespace lobe::gpu {

double SliceReference::levelOfDetail(int width, int height) const {
  // The slice maps the texture onto the viewport: du/dx = 1 / width, dv/dy = 1 / height,
  // so GL's scale factor rho is the larger of texels-per-pixel along x and y.
  const ParameterMip& finest = mips_.mip(0);
  const double rho =
      std::max(double(finest.width) / double(width), double(finest.height) / double(height));
  return std::clamp(std::log2(rho), 0.0, double(mips_.count() - 1));
}

std::vector<SliceReference::Tap> SliceReference::taps(double u, double v, double lod,
                                                      TextureFilter filter) const {
  const int maxMip = mips_.count() - 1;
  lod = std::clamp(lod, 0.0, double(maxMip));
  std::vector<Tap> out;
  auto clampTo = [](int i, int n) { return std::clamp(i, 0, n - 1); };
  if (filter == TextureFilter::Nearest) {
    // GL_NEAREST_MIPMAP_NEAREST: the level nearest lod (GL 4.5, 8.14.3), the texel
    // that holds uv.
    const int m = std::clamp(int(std::ceil(lod + 0.5)) - 1, 0, maxMip);
    const ParameterMip& mip = mips_.mip(m);
    out.push_back({m, clampTo(int(std::floor(u * mip.width)), mip.width),
                   clampTo(int(std::floor(v * mip.height)), mip.height), 1.0});
    return out;
  }
  // GL_LINEAR_MIPMAP_LINEAR: bilinear in floor(lod) and the next level, blended by
  // the fraction (GL 4.5, 8.14.2-8.14.3; lod <= 0 magnifies: level 0 alone).
  const int m0 = int(std::floor(lod));
  const double f = lod - m0;
  for (int i = 0; i < 2; ++i) {
    const int m = std::min(m0 + i, maxMip);
    const double levelWeight = i == 0 ? 1.0 - f : f;
    if (levelWeight == 0.0) continue;
    const ParameterMip& mip = mips_.mip(m);
    const double s = u * mip.width - 0.5, t = v * mip.height - 0.5;
    const int x0 = int(std::floor(s)), y0 = int(std::floor(t));
    const double a = s - x0, b = t - y0;
    for (int k = 0; k < 4; ++k) {
      const int dx = k & 1, dy = k >> 1;
      const double w = levelWeight * (dx ? a : 1.0 - a) * (dy ? b : 1.0 - b);
      out.push_back({m, clampTo(x0 + dx, mip.width), clampTo(y0 + dy, mip.height), w});
    }
  }
  return out;
}

Eigen::Vector3d SliceReference::evaluate(double u, double v, double lod, const Eigen::Vector3d& l,
                                         const Eigen::Vector3d& w,
                                         const RenderOptions& options) const {
  if (options.mode == RenderMode::RawData)
    throw InputError("the CPU slice renders the fitted parameters only (not --mode raw)");
  // Section 6.3: a light below the horizon adds nothing.
  if (l.z() <= 0.0) return Eigen::Vector3d::Zero();
  const ParameterLayout& L = mips_.layout();
  const std::vector<Tap> taps = this->taps(u, v, lod, options.filter);
  if (options.mode == RenderMode::FilterThenReconstruct) {
    // The blended parameter vector; model::evaluate normalises the blended centres.
    std::vector<double> x(std::size_t(L.size()), 0.0);
    for (const Tap& t : taps) {
      const double* p = mips_.texel(t.mip, t.x, t.y);
      for (int i = 0; i < L.size(); ++i) x[std::size_t(i)] += t.weight * p[i];
    }
    return model::evaluate(L, x.data(), l, w);
  }
  Eigen::Vector3d rho = Eigen::Vector3d::Zero();
  for (const Tap& t : taps)
    rho += t.weight * model::evaluate(L, mips_.texel(t.mip, t.x, t.y), l, w);
  return rho;
}

std::vector<float> SliceReference::render(int width, int height, const Eigen::Vector3d& l,
                                          const Eigen::Vector3d& v,
                                          const RenderOptions& options) const {
  const double lod = options.lod ? double(*options.lod) : levelOfDetail(width, height);
  std::vector<float> rgb(std::size_t(width) * std::size_t(height) * 3);
  const Eigen::Vector3d ln = l.normalized(), vn = v.normalized();
  tbb::parallel_for(0, height, [&](int y) {
    for (int x = 0; x < width; ++x) {
      const Eigen::Vector3d rho =
          evaluate((x + 0.5) / width, (y + 0.5) / height, lod, ln, vn, options);
      for (int c = 0; c < 3; ++c)
        rgb[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 3 + std::size_t(c)] =
            float(rho[c]);
    }
  });
  return rgb;
}

}  // namespace lobe::gpu
