#include "ParameterTextures.h"

#include <Imath/half.h>

#include <string>
#include <vector>

#include "RenderBindings.h"
#include "lobe/gpu/GlContext.h"

namespace lobe::gpu {

namespace {

// glTexStorage3D + one glTexSubImage3D per mip; `fill(m, layer, texel, rgba)` writes
// the four halves of one texel.
template <typename Fill>
GlTexture uploadArray(const ParameterMips& mips, int layers, Fill fill) {
  GlTexture tex = createTexture(GL_TEXTURE_2D_ARRAY);
  const ParameterMip& finest = mips.mip(0);
  glTexStorage3D(GL_TEXTURE_2D_ARRAY, mips.count(), GL_RGBA16F, finest.width, finest.height,
                 layers);
  std::vector<Imath::half> data;
  for (int m = 0; m < mips.count(); ++m) {
    const ParameterMip& mip = mips.mip(m);
    const std::size_t texels = std::size_t(mip.width) * std::size_t(mip.height);
    data.assign(texels * std::size_t(layers) * 4, Imath::half(0.0f));
    for (int layer = 0; layer < layers; ++layer)
      for (std::size_t t = 0; t < texels; ++t)
        fill(mips.mip(m).params.data() + t * std::size_t(mips.layout().size()), layer,
             data.data() + (std::size_t(layer) * texels + t) * 4);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 2);
    glTexSubImage3D(GL_TEXTURE_2D_ARRAY, m, 0, 0, 0, mip.width, mip.height, layers, GL_RGBA,
                    GL_HALF_FLOAT, data.data());
  }
  // Immutable storage already clamps to its levels; saying so keeps the chain's end
  // explicit where ParameterMips dropped levels that left GL's floor(size / 2) chain.
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_BASE_LEVEL, 0);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAX_LEVEL, mips.count() - 1);
  return tex;
}

Imath::half h(double v) {
  return Imath::half(float(v));  // exact: ParameterMips holds half-quantised values
}

}  // namespace

ParameterTextures::ParameterTextures(GlContext& context, const ParameterMips& mips)
    : layout_(mips.layout()),
      width_(mips.mip(0).width),
      height_(mips.mip(0).height),
      mipCount_(mips.count()) {
  context.checkCurrent();
  const ParameterLayout L = layout_;
  if (layers(1) > context.maxArrayTextureLayers())
    throw GpuError("parameter textures: J * Np = " + std::to_string(layers(1)) +
                   " layers, the driver allows " + std::to_string(context.maxArrayTextureLayers()));
  if (width_ > context.maxTextureSize() || height_ > context.maxTextureSize())
    throw GpuError("parameter textures: " + std::to_string(width_) + "x" + std::to_string(height_) +
                   " texels, the driver allows " + std::to_string(context.maxTextureSize()));
  mu_ = uploadArray(mips, layers(0), [&](const double* x, int j, Imath::half* out) {
    for (int c = 0; c < 3; ++c) out[c] = h(x[L.mu(j, c)]);
  });
  centre_ = uploadArray(mips, layers(1), [&](const double* x, int layer, Imath::half* out) {
    const int j = layer / L.Np, n = layer % L.Np;
    for (int a = 0; a < 3; ++a) out[a] = h(x[L.xi(j, n) + a]);
    out[3] = h(x[L.lambda(j, n)]);
  });
  alpha_ = uploadArray(mips, layers(2), [&](const double* x, int layer, Imath::half* out) {
    for (int i = 0; i < 4; ++i) {
      const int n = 2 * layer + i / 2;
      if (n < L.Np) out[i] = h(x[L.alpha(n, i % 2)]);
    }
  });
  glBindTexture(GL_TEXTURE_2D_ARRAY, 0);
  checkGlError("ParameterTextures upload");
}

int ParameterTextures::layers(int category) const {
  switch (category) {
    case 0:
      return layout_.J;
    case 1:
      return layout_.J * layout_.Np;
    default:
      return (layout_.Np + 1) / 2;
  }
}

void ParameterTextures::bind(TextureFilter filter, bool repeat) const {
  const GLint minFilter =
      filter == TextureFilter::Trilinear ? GL_LINEAR_MIPMAP_LINEAR : GL_NEAREST_MIPMAP_NEAREST;
  const GLint magFilter = filter == TextureFilter::Trilinear ? GL_LINEAR : GL_NEAREST;
  const GLint wrap = repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
  const GLuint names[] = {mu_.get(), centre_.get(), alpha_.get()};
  const int units[] = {render::kUnitMu, render::kUnitCentre, render::kUnitAlpha};
  for (int i = 0; i < 3; ++i) {
    glActiveTexture(GLenum(GL_TEXTURE0 + units[i]));
    glBindTexture(GL_TEXTURE_2D_ARRAY, names[i]);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, minFilter);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, magFilter);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, wrap);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, wrap);
  }
  glActiveTexture(GL_TEXTURE0);
}

}  // namespace lobe::gpu
