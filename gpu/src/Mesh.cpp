#include "lobe/gpu/Mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace lobe::gpu {

namespace {

using Eigen::Vector3f;

constexpr float kPi = std::numbers::pi_v<float>;

// The vertex with frame (N, T) and B's sign chosen so that B points towards -dP/dv
// (up the image).
MeshVertex vertex(const Vector3f& p, const Vector3f& n, const Vector3f& dPdu, const Vector3f& dPdv,
                  float u, float v) {
  const Vector3f N = n.normalized();
  Vector3f T = dPdu - N * N.dot(dPdu);
  if (T.squaredNorm() < 1e-20f) T = N.unitOrthogonal();  // degenerate (a pole): any tangent
  T.normalize();
  const float sign = N.cross(T).dot(-dPdv) >= 0.0f ? 1.0f : -1.0f;
  return {{p.x(), p.y(), p.z()}, {N.x(), N.y(), N.z()}, {T.x(), T.y(), T.z(), sign}, {u, v}};
}

}  // namespace

void Mesh::addGridIndices(int columns, int rows) {
  // (columns + 1) x (rows + 1) vertices, row-major; counter-clockwise seen from the
  // side the normal points to, when dP/du x dP/dv = -N (v runs down the image).
  const auto at = [&](int i, int j) { return std::uint32_t(j * (columns + 1) + i); };
  for (int j = 0; j < rows; ++j)
    for (int i = 0; i < columns; ++i) {
      const std::uint32_t a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      indices_.insert(indices_.end(), {a, d, c, a, c, b});
    }
}

Mesh Mesh::plane(float size, int divisions) {
  divisions = std::max(divisions, 1);
  Mesh m;
  for (int j = 0; j <= divisions; ++j)
    for (int i = 0; i <= divisions; ++i) {
      const float u = float(i) / float(divisions), v = float(j) / float(divisions);
      m.vertices_.push_back(vertex({(u - 0.5f) * size, 0.0f, (v - 0.5f) * size}, Vector3f::UnitY(),
                                   Vector3f::UnitX(), Vector3f::UnitZ(), u, v));
    }
  m.addGridIndices(divisions, divisions);
  return m;
}

Mesh Mesh::sphere(float radius, int rings, int segments) {
  rings = std::max(rings, 2);
  segments = std::max(segments, 3);
  Mesh m;
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i <= segments; ++i) {
      const float u = float(i) / float(segments), v = float(j) / float(rings);
      const float phi = 2.0f * kPi * u, theta = kPi * v;
      const Vector3f n(std::sin(theta) * std::cos(phi), std::cos(theta),
                       -std::sin(theta) * std::sin(phi));
      // Analytic derivatives (the ones at the poles vanish in u: vertex() copes).
      const Vector3f dPdu =
          2.0f * kPi *
          Vector3f(-std::sin(theta) * std::sin(phi), 0.0f, -std::sin(theta) * std::cos(phi));
      const Vector3f dPdv = kPi * Vector3f(std::cos(theta) * std::cos(phi), -std::sin(theta),
                                           -std::cos(theta) * std::sin(phi));
      // At the poles, T follows the neighbouring ring's longitude.
      const Vector3f along =
          dPdu.squaredNorm() > 1e-12f ? dPdu : Vector3f(-std::sin(phi), 0.0f, -std::cos(phi));
      m.vertices_.push_back(vertex(radius * n, n, along, dPdv, u, v));
    }
  m.addGridIndices(segments, rings);
  m.twoSided_ = false;
  return m;
}

Mesh Mesh::parametric(int divisionsS, int divisionsT,
                      const std::function<Eigen::Vector3f(float, float)>& P, bool flip) {
  divisionsS = std::max(divisionsS, 1);
  divisionsT = std::max(divisionsT, 1);
  Mesh m;
  const float h = 1e-3f;  // central-difference step in parameter space
  for (int j = 0; j <= divisionsT; ++j)
    for (int i = 0; i <= divisionsS; ++i) {
      const float s = float(i) / float(divisionsS), t = float(j) / float(divisionsT);
      const Vector3f dPds = (P(s + h, t) - P(s - h, t)) / (2.0f * h);
      const Vector3f dPdt = (P(s, t + h) - P(s, t - h)) / (2.0f * h);
      Vector3f n = dPds.cross(dPdt);
      if (flip) n = -n;
      m.vertices_.push_back(vertex(P(s, t), n, dPds, dPdt, s, t));
    }
  m.addGridIndices(divisionsS, divisionsT);
  if (!flip)  // keep counter-clockwise towards the normal (addGridIndices assumes -N)
    for (std::size_t k = 0; k < m.indices_.size(); k += 3)
      std::swap(m.indices_[k + 1], m.indices_[k + 2]);
  return m;
}

Mesh Mesh::cloth(float size, int divisions) {
  // Folds hang down from a bar along x at the top edge: their depth grows towards
  // the free edge, plus a slow sag and a fine crossing wrinkle, like a napkin on a rail.
  const auto P = [size](float s, float t) {
    const float x = (s - 0.5f) * size;
    const float drop = t * size;
    const float fold = 0.12f * size * t * std::sin(2.0f * kPi * 3.0f * s);
    const float sag = 0.08f * size * std::sin(kPi * s) * t * t;
    const float wrinkle = 0.015f * size * std::sin(2.0f * kPi * (5.0f * t + 2.0f * s));
    return Vector3f(x, 0.5f * size - drop + sag, fold + wrinkle);
  };
  // dP/ds x dP/dt = (+x) x (-y) = -z: the folds face +z after the flip.
  return parametric(divisions, divisions, P, true);
}

Eigen::Vector3f Mesh::centre() const {
  Vector3f lo = Vector3f::Constant(1e30f), hi = Vector3f::Constant(-1e30f);
  for (const MeshVertex& v : vertices_) {
    const Vector3f p(v.position[0], v.position[1], v.position[2]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return 0.5f * (lo + hi);
}

float Mesh::radius() const {
  const Vector3f c = centre();
  float r = 0.0f;
  for (const MeshVertex& v : vertices_)
    r = std::max(r, (Vector3f(v.position[0], v.position[1], v.position[2]) - c).norm());
  return r;
}

}  // namespace lobe::gpu
