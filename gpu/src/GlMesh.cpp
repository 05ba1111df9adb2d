#include "GlMesh.h"

#include <cstddef>

#include "lobe/gpu/GlContext.h"

namespace lobe::gpu {

GlMesh::GlMesh(GlContext& context, const Mesh& mesh)
    : indexCount_(int(mesh.indices().size())), twoSided_(mesh.twoSided()) {
  context.checkCurrent();
  vao_ = createVertexArray();
  glBindVertexArray(vao_.get());
  vertices_ = createBuffer(GLsizeiptr(mesh.vertices().size() * sizeof(MeshVertex)),
                           mesh.vertices().data(), GL_STATIC_DRAW);
  indices_ = createBuffer(GLsizeiptr(mesh.indices().size() * sizeof(std::uint32_t)),
                          mesh.indices().data(), GL_STATIC_DRAW);
  glBindBuffer(GL_ARRAY_BUFFER, vertices_.get());
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.get());  // recorded in the vertex array
  const GLsizei stride = sizeof(MeshVertex);
  const struct {
    GLuint location;
    GLint size;
    std::size_t offset;
  } attributes[] = {{0, 3, offsetof(MeshVertex, position)},
                    {1, 3, offsetof(MeshVertex, normal)},
                    {2, 4, offsetof(MeshVertex, tangent)},
                    {3, 2, offsetof(MeshVertex, uv)}};
  for (const auto& a : attributes) {
    glEnableVertexAttribArray(a.location);
    glVertexAttribPointer(a.location, a.size, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<const void*>(a.offset));
  }
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  checkGlError("GlMesh upload");
}

void GlMesh::draw() const {
  glBindVertexArray(vao_.get());
  glDrawElements(GL_TRIANGLES, indexCount_, GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
}

}  // namespace lobe::gpu
