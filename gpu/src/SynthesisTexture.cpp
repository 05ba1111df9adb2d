#include "SynthesisTexture.h"

#include <string>

#include "RenderBindings.h"
#include "lobe/gpu/GlContext.h"

namespace lobe::gpu {

SynthesisTexture::SynthesisTexture(GlContext& context, const synth::CoordinateMap& map, int levels)
    : width_(map.width),
      height_(map.height),
      sampleWidth_(map.sampleWidth),
      sampleHeight_(map.sampleHeight) {
  context.checkCurrent();
  if (width_ > context.maxTextureSize() || height_ > context.maxTextureSize())
    throw GpuError("synthesis map: " + std::to_string(width_) + "x" + std::to_string(height_) +
                   " texels, the driver allows " + std::to_string(context.maxTextureSize()));
  const std::vector<synth::CoordinateMap> mips = synth::coordinateMips(map, std::max(1, levels));
  texture_ = createTexture(GL_TEXTURE_2D);
  glTexStorage2D(GL_TEXTURE_2D, GLsizei(mips.size()), GL_RG16UI, width_, height_);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 2);
  for (std::size_t m = 0; m < mips.size(); ++m)
    glTexSubImage2D(GL_TEXTURE_2D, GLint(m), 0, 0, mips[m].width, mips[m].height, GL_RG_INTEGER,
                    GL_UNSIGNED_SHORT, mips[m].xy.data());
  // Integer textures are complete only with nearest filters.
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST_MIPMAP_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_BASE_LEVEL, 0);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAX_LEVEL, GLint(mips.size()) - 1);
  glBindTexture(GL_TEXTURE_2D, 0);
  checkGlError("SynthesisTexture upload");
}

void SynthesisTexture::bind() const {
  glActiveTexture(GLenum(GL_TEXTURE0 + render::kUnitSynthesis));
  glBindTexture(GL_TEXTURE_2D, texture_.get());
  glActiveTexture(GL_TEXTURE0);
}

}  // namespace lobe::gpu
