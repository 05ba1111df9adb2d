#pragma once
// The measured direction pairs of a BTF and their quadrature weights.
// Shared by readers, the fitter and (later) the slice views (README.md, "Layout").

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace lobe {

// One measured direction, in the tangent frame with z up (docs/MODEL.md, "Data").
struct Direction {
  double thetaDeg = 0.0;
  double phiDeg = 0.0;
  Eigen::Vector3d w = Eigen::Vector3d::UnitZ();

  static Direction fromDegrees(double thetaDeg, double phiDeg);
};

// K = nL x nV pairs, ordered view-major with the light fastest:
// pair k = v * nL + l, as in the UBO2014 U matrix rows (docs/FORMATS.md).
class Sampling {
 public:
  Sampling() = default;
  Sampling(std::vector<Direction> lights, std::vector<Direction> views);

  // Bonn UBO2003 rings: theta 0..75 step 15 with 1, 6, 12, 18, 20, 24 azimuths (81).
  static std::vector<Direction> ubo2003Directions();
  static Sampling ubo2003();

  int lightCount() const { return int(lights_.size()); }
  int viewCount() const { return int(views_.size()); }
  int pairCount() const { return lightCount() * viewCount(); }
  const std::vector<Direction>& lights() const { return lights_; }
  const std::vector<Direction>& views() const { return views_; }
  const Direction& light(int k) const { return lights_[k % lightCount()]; }
  const Direction& view(int k) const { return views_[k / lightCount()]; }
  int pairIndex(int lightIndex, int viewIndex) const {
    return viewIndex * lightCount() + lightIndex;
  }

  // Quadrature weight w_k of Eq. (10); uniform (1) unless set.
  float weight(int k) const { return weights_.empty() ? 1.0f : weights_[k]; }
  void setWeights(std::vector<float> w) { weights_ = std::move(w); }
  const std::vector<float>& weights() const { return weights_; }

 private:
  std::vector<Direction> lights_;
  std::vector<Direction> views_;
  std::vector<float> weights_;
};

}  // namespace lobe
