#pragma once
// Triangle meshes to show a BTF on (CPU data; GlMesh puts one on the GPU): a
// plane, a UV sphere and a draped cloth. Every vertex carries the tangent frame the
// BTF is defined in (docs/MODEL.md "Data": z up = the normal):
//
//   x = tangent T = dP/du (along texel columns, increasing x),
//   y = B = tangent.w * cross(N, T), towards decreasing v (up the sample image, whose
//       row 0 is at v = 0),
//   z = N.
//
// so phi = 0 points along +u and phi = 90 degrees up the image, as in a slice.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <vector>

namespace lobe::gpu {

// One vertex as the scene shader's attributes read it (locations 0..3).
struct MeshVertex {
  float position[3];
  float normal[3];
  float tangent[4];  // xyz = T, w = +-1: the sign that makes B point up the image
  float uv[2];
};
static_assert(sizeof(MeshVertex) == 48, "MeshVertex is read with a 48-byte stride");

class Mesh {
 public:
  // A size x size square in the xz plane at y = 0, normal +y; the image's top row at
  // -z (away from a camera on +z), u along +x.
  static Mesh plane(float size = 2.0f, int divisions = 1);
  // A sphere at the origin; u runs once around (longitude, from +x towards -z), v
  // from the north pole (+y, v = 0) to the south pole.
  static Mesh sphere(float radius = 1.0f, int rings = 64, int segments = 128);
  // A square of cloth draped over an invisible bar: hanging folds along x, a sag
  // and a few wrinkles (for the GUI's viewport).
  static Mesh cloth(float size = 2.0f, int divisions = 96);
  // A grid over a parametric surface P(s, t), s, t in [0, 1] (u = s, v = t), with
  // normals and tangents from central differences; the normal is dP/ds x dP/dt
  // flipped if `flip`.
  static Mesh parametric(int divisionsS, int divisionsT,
                         const std::function<Eigen::Vector3f(float, float)>& P, bool flip);

  const std::vector<MeshVertex>& vertices() const { return vertices_; }
  const std::vector<std::uint32_t>& indices() const { return indices_; }
  // Open surfaces show both sides (the back as the mirror image); closed ones are
  // drawn with back faces culled.
  bool twoSided() const { return twoSided_; }
  // Centre and radius of a bounding sphere (to frame a camera).
  Eigen::Vector3f centre() const;
  float radius() const;

 private:
  void addGridIndices(int columns, int rows);
  std::vector<MeshVertex> vertices_;
  std::vector<std::uint32_t> indices_;
  bool twoSided_ = true;
};

}  // namespace lobe::gpu
