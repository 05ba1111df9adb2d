#pragma once
// Section 6.3's coordinate map S on the GPU (synth/CoordinateSynthesis.h): an
// RG16UI 2D texture, texel p of mip m = the sample texel of the parameters' mip m
// that surface texel p of mip m shows (synth::coordinateMips), with as many mips
// as the parameter textures. render/parameters.glsl reads it with texelFetch
// (integer textures do not filter): the parameters are filtered across the
// surface's synthesized neighbours, not the sample's.

#include "GlObjects.h"
#include "lobe/synth/CoordinateSynthesis.h"

namespace lobe::gpu {

class GlContext;

class SynthesisTexture {
 public:
  // Uploads `map` and its mips for a parameter chain of `levels` mips (the
  // context must be current). Throws GpuError if the driver refuses the size.
  SynthesisTexture(GlContext& context, const synth::CoordinateMap& map, int levels);

  int width() const { return width_; }
  int height() const { return height_; }
  int sampleWidth() const { return sampleWidth_; }
  int sampleHeight() const { return sampleHeight_; }
  void bind() const;  // to render::kUnitSynthesis

 private:
  int width_ = 0, height_ = 0, sampleWidth_ = 0, sampleHeight_ = 0;
  GlTexture texture_;
};

}  // namespace lobe::gpu
