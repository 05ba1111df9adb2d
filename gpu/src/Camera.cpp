#include "lobe/gpu/Camera.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace lobe::gpu {

namespace {
constexpr float kDegree = std::numbers::pi_v<float> / 180.0f;
// Keeps the eye off the up axis, where the look-at frame degenerates.
constexpr float kMaxElevationDeg = 89.0f;
}  // namespace

Camera Camera::orbit(const Eigen::Vector3f& target, float distance, float azimuthDeg,
                     float elevationDeg, float fovYDeg) {
  Camera c;
  c.target = target;
  c.fovYDeg = fovYDeg;
  const float az = azimuthDeg * kDegree;
  const float el = std::clamp(elevationDeg, -kMaxElevationDeg, kMaxElevationDeg) * kDegree;
  c.eye = target + distance * Eigen::Vector3f(std::cos(el) * std::sin(az), std::sin(el),
                                              std::cos(el) * std::cos(az));
  return c;
}

void Camera::orbitBy(float azimuthDeg, float elevationDeg) {
  const Eigen::Vector3f d = eye - target;
  const float r = d.norm();
  const float azimuth = std::atan2(d.x(), d.z()) / kDegree + azimuthDeg;
  const float elevation = std::asin(std::clamp(d.y() / r, -1.0f, 1.0f)) / kDegree + elevationDeg;
  const Camera moved = orbit(target, r, azimuth, elevation, fovYDeg);
  eye = moved.eye;
}

void Camera::dolly(float factor) {
  eye = target + (eye - target) * std::max(factor, 1e-3f);
}

Eigen::Matrix4f Camera::view() const {
  const Eigen::Vector3f f = (target - eye).normalized();
  Eigen::Vector3f s = f.cross(up);
  if (s.squaredNorm() < 1e-12f) s = f.unitOrthogonal();  // looking along up
  s.normalize();
  const Eigen::Vector3f u = s.cross(f);
  Eigen::Matrix4f m = Eigen::Matrix4f::Identity();
  m.block<1, 3>(0, 0) = s.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -s.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m;
}

Eigen::Matrix4f Camera::projection(float aspect) const {
  const float t = 1.0f / std::tan(0.5f * fovYDeg * kDegree);
  Eigen::Matrix4f p = Eigen::Matrix4f::Zero();
  p(0, 0) = t / aspect;
  p(1, 1) = t;
  p(2, 2) = (farPlane + nearPlane) / (nearPlane - farPlane);
  p(2, 3) = 2.0f * farPlane * nearPlane / (nearPlane - farPlane);
  p(3, 2) = -1.0f;
  return p;
}

}  // namespace lobe::gpu
