#pragma once
// A framebuffer object to render into without a window: one float colour texture
// (RGBA32F, or RGBA16F for speed) and a depth buffer, read back as linear RGB.

#include <vector>

#include "GlObjects.h"

namespace lobe::gpu {

class GlContext;

class OffscreenTarget {
 public:
  enum class Precision { Float32, Float16 };
  OffscreenTarget(GlContext& context, int width, int height,
                  Precision precision = Precision::Float32);

  int width() const { return width_; }
  int height() const { return height_; }
  // Binds the framebuffer, sets the viewport and clears colour (to 0) and depth.
  void bindAndClear() const;
  // The colour as width x height RGB floats, top row first (io/ImageFile.h's order;
  // GL's row 0 is the bottom one).
  std::vector<float> readRgb() const;
  GLuint colourTexture() const { return colour_.get(); }
  GLuint framebuffer() const { return fbo_.get(); }

 private:
  int width_, height_;
  GlTexture colour_;
  GlRenderbuffer depth_;
  GlFramebuffer fbo_;
};

}  // namespace lobe::gpu
