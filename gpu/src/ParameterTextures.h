#pragma once
// The fitted parameters on the GPU as section 6.3 stores them: one 2D texture
// array per parameter category, half floats, one mip level per pyramid level
// (ParameterMips: finest = mip 0), so the hardware's trilinear filter blends the
// parameters of neighbouring texels and levels (filter-then-reconstruct).
//
//   mu      J layers        RGBA16F  (mu_j.rgb, 0)
//   centres J * Np layers   RGBA16F  (xiHat_jn.xyz, lambda_jn), layer j Np + n
//   alphas  ceil(Np/2)      RGBA16F  (alpha_n, alpha_n+1), layer n / 2
//
// render/parameters.glsl reads them. Texel (x, y) of the project is texel (x, y)
// of every mip: row y = 0 (the top image row) is GL row 0, at v = 0.

#include "GlObjects.h"
#include "lobe/gpu/ParameterMips.h"
#include "lobe/gpu/RenderTypes.h"

namespace lobe::gpu {

class GlContext;

class ParameterTextures {
 public:
  // Uploads every mip of `mips` (the context must be current). Throws GpuError if
  // the driver refuses (too many layers or too large).
  ParameterTextures(GlContext& context, const ParameterMips& mips);

  const ParameterLayout& layout() const { return layout_; }
  int width() const { return width_; }
  int height() const { return height_; }
  int mipCount() const { return mipCount_; }
  int layers(int category) const;  // 0 mu, 1 centres, 2 alphas

  // Binds the three arrays to their units (RenderBindings.h) with `filter` and
  // REPEAT (tiling a surface) or CLAMP_TO_EDGE (a texture-space slice) wrapping.
  void bind(TextureFilter filter, bool repeat) const;

 private:
  ParameterLayout layout_;
  int width_ = 0, height_ = 0, mipCount_ = 0;
  GlTexture mu_, centre_, alpha_;
};

}  // namespace lobe::gpu
