#include "OffscreenTarget.h"

#include <string>

#include "lobe/gpu/GlContext.h"

namespace lobe::gpu {

OffscreenTarget::OffscreenTarget(GlContext& context, int width, int height, Precision precision)
    : width_(width), height_(height) {
  context.checkCurrent();
  if (width < 1 || height < 1 || width > context.maxTextureSize() ||
      height > context.maxTextureSize())
    throw GpuError("offscreen target: " + std::to_string(width) + "x" + std::to_string(height) +
                   " is outside 1.." + std::to_string(context.maxTextureSize()));
  colour_ = createTexture(GL_TEXTURE_2D);
  glTexStorage2D(GL_TEXTURE_2D, 1, precision == Precision::Float32 ? GL_RGBA32F : GL_RGBA16F, width,
                 height);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glBindTexture(GL_TEXTURE_2D, 0);
  depth_ = createRenderbuffer();
  glBindRenderbuffer(GL_RENDERBUFFER, depth_.get());
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, 0);
  fbo_ = createFramebuffer();
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_.get());
  glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, colour_.get(), 0);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_.get());
  const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  if (status != GL_FRAMEBUFFER_COMPLETE)
    throw GpuError("offscreen target: framebuffer incomplete (status " + std::to_string(status) +
                   ")");
  checkGlError("OffscreenTarget");
}

void OffscreenTarget::bindAndClear() const {
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_.get());
  glViewport(0, 0, width_, height_);
  glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

std::vector<float> OffscreenTarget::readRgb() const {
  std::vector<float> rgba(std::size_t(width_) * std::size_t(height_) * 4);
  glBindFramebuffer(GL_FRAMEBUFFER, fbo_.get());
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
  glReadPixels(0, 0, width_, height_, GL_RGBA, GL_FLOAT, rgba.data());
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  checkGlError("OffscreenTarget::readRgb");
  std::vector<float> rgb(std::size_t(width_) * std::size_t(height_) * 3);
  for (int y = 0; y < height_; ++y)
    for (int x = 0; x < width_; ++x)
      for (int c = 0; c < 3; ++c)
        rgb[(std::size_t(height_ - 1 - y) * std::size_t(width_) + std::size_t(x)) * 3 +
            std::size_t(c)] =
            rgba[(std::size_t(y) * std::size_t(width_) + std::size_t(x)) * 4 + std::size_t(c)];
  return rgb;
}

}  // namespace lobe::gpu
