#pragma once
// Owning handles for GL buffers, textures and framebuffers (move-only), so every
// GPU object is released with its owner, on the context's thread.

#include <epoxy/gl.h>

#include <utility>

namespace lobe::gpu {

template <void (*Delete)(GLuint)>
class GlName {
 public:
  GlName() = default;
  explicit GlName(GLuint id) : id_(id) {}
  ~GlName() { reset(); }
  GlName(GlName&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  GlName& operator=(GlName&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, 0);
    }
    return *this;
  }
  GlName(const GlName&) = delete;
  GlName& operator=(const GlName&) = delete;
  GLuint get() const { return id_; }
  explicit operator bool() const { return id_ != 0; }
  void reset() {
    if (id_) Delete(id_);
    id_ = 0;
  }

 private:
  GLuint id_ = 0;
};

namespace detail {
void deleteBuffer(GLuint id);
void deleteTexture(GLuint id);
void deleteFramebuffer(GLuint id);
void deleteRenderbuffer(GLuint id);
void deleteVertexArray(GLuint id);
}  // namespace detail

using GlBuffer = GlName<detail::deleteBuffer>;
using GlTexture = GlName<detail::deleteTexture>;
using GlFramebuffer = GlName<detail::deleteFramebuffer>;
using GlRenderbuffer = GlName<detail::deleteRenderbuffer>;
using GlVertexArray = GlName<detail::deleteVertexArray>;

// New names (glCreate*, DSA: GL 4.5; falls back to glGen* + bind on 4.3).
GlBuffer createBuffer();
GlTexture createTexture(GLenum target);
GlFramebuffer createFramebuffer();
GlRenderbuffer createRenderbuffer();
GlVertexArray createVertexArray();

// A buffer with `bytes` of storage (glBufferData, GL_DYNAMIC_DRAW), optionally filled.
GlBuffer createBuffer(GLsizeiptr bytes, const void* data, GLenum usage = GL_DYNAMIC_DRAW);

}  // namespace lobe::gpu
