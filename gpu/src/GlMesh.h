#pragma once
// A Mesh on the GPU: vertex and index buffers and the vertex array that feeds the
// scene shader's attributes (render/scene.vert, locations 0..3).

#include "GlObjects.h"
#include "lobe/gpu/Mesh.h"

namespace lobe::gpu {

class GlContext;

class GlMesh {
 public:
  GlMesh(GlContext& context, const Mesh& mesh);
  // glDrawElements of every triangle, with this mesh's vertex array bound.
  void draw() const;
  int indexCount() const { return indexCount_; }
  bool twoSided() const { return twoSided_; }

 private:
  GlBuffer vertices_, indices_;
  GlVertexArray vao_;
  int indexCount_ = 0;
  bool twoSided_ = true;
};

}  // namespace lobe::gpu
