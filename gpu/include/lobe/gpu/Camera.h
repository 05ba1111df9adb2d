#pragma once
// An orbit camera: a perspective eye looking at a target, moved around it by
// azimuth and elevation (the GUI's viewport drags) or placed explicitly (scene
// files). Matrices follow GL's conventions: right-handed view space looking down
// -z, clip depth in [-1, 1], column vectors.

#include <Eigen/Core>

namespace lobe::gpu {

class Camera {
 public:
  Eigen::Vector3f eye{0.0f, 0.0f, 3.0f};
  Eigen::Vector3f target{0.0f, 0.0f, 0.0f};
  Eigen::Vector3f up{0.0f, 1.0f, 0.0f};
  float fovYDeg = 40.0f;  // vertical field of view
  float nearPlane = 0.05f, farPlane = 100.0f;

  // The eye at `distance` from `target`, azimuth about +y from +z towards +x,
  // elevation above the xz plane (degrees).
  static Camera orbit(const Eigen::Vector3f& target, float distance, float azimuthDeg,
                      float elevationDeg, float fovYDeg = 40.0f);
  // Turns the eye about the target (elevation kept inside (-89, 89) degrees).
  void orbitBy(float azimuthDeg, float elevationDeg);
  // Moves the eye towards (factor < 1) or away from the target.
  void dolly(float factor);
  float distance() const { return (eye - target).norm(); }

  Eigen::Matrix4f view() const;
  Eigen::Matrix4f projection(float aspect) const;
};

}  // namespace lobe::gpu
