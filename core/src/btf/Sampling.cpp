#include "lobe/btf/Sampling.h"

#include <cmath>
#include <numbers>

namespace lobe {

Direction Direction::fromDegrees(double thetaDeg, double phiDeg) {
  const double t = thetaDeg * std::numbers::pi / 180.0;
  const double p = phiDeg * std::numbers::pi / 180.0;
  Direction d;
  d.thetaDeg = thetaDeg;
  d.phiDeg = phiDeg;
  d.w = Eigen::Vector3d(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
  return d;
}

Sampling::Sampling(std::vector<Direction> lights, std::vector<Direction> views)
    : lights_(std::move(lights)), views_(std::move(views)) {}

std::vector<Direction> Sampling::ubo2003Directions() {
  const int thetas[] = {0, 15, 30, 45, 60, 75};
  const int azimuths[] = {1, 6, 12, 18, 20, 24};
  std::vector<Direction> dirs;
  for (int ring = 0; ring < 6; ++ring)
    for (int a = 0; a < azimuths[ring]; ++a)
      dirs.push_back(Direction::fromDegrees(thetas[ring], 360.0 * a / azimuths[ring]));
  return dirs;
}

Sampling Sampling::ubo2003() {
  return Sampling(ubo2003Directions(), ubo2003Directions());
}

}  // namespace lobe
