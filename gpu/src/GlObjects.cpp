#include "GlObjects.h"

namespace lobe::gpu {

namespace detail {
void deleteBuffer(GLuint id) {
  glDeleteBuffers(1, &id);
}
void deleteTexture(GLuint id) {
  glDeleteTextures(1, &id);
}
void deleteFramebuffer(GLuint id) {
  glDeleteFramebuffers(1, &id);
}
void deleteRenderbuffer(GLuint id) {
  glDeleteRenderbuffers(1, &id);
}
void deleteVertexArray(GLuint id) {
  glDeleteVertexArrays(1, &id);
}
}  // namespace detail

// glGen* (GL 4.3 has no glCreate*); a texture's target is fixed at its first bind.
GlBuffer createBuffer() {
  GLuint id = 0;
  glGenBuffers(1, &id);
  return GlBuffer(id);
}
GlTexture createTexture(GLenum target) {
  GLuint id = 0;
  glGenTextures(1, &id);
  glBindTexture(target, id);
  return GlTexture(id);
}
GlFramebuffer createFramebuffer() {
  GLuint id = 0;
  glGenFramebuffers(1, &id);
  return GlFramebuffer(id);
}
GlRenderbuffer createRenderbuffer() {
  GLuint id = 0;
  glGenRenderbuffers(1, &id);
  return GlRenderbuffer(id);
}
GlVertexArray createVertexArray() {
  GLuint id = 0;
  glGenVertexArrays(1, &id);
  return GlVertexArray(id);
}

GlBuffer createBuffer(GLsizeiptr bytes, const void* data, GLenum usage) {
  GlBuffer b = createBuffer();
  glBindBuffer(GL_COPY_WRITE_BUFFER, b.get());
  glBufferData(GL_COPY_WRITE_BUFFER, bytes, data, usage);
  glBindBuffer(GL_COPY_WRITE_BUFFER, 0);
  return b;
}

}  // namespace lobe::gpu
