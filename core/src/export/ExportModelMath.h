#pragma once
// Helpers shared by the export model's sources (private to core/src/export):
// rounding to the stored precision, rho^ of a texel, error sums, and the slot
// assignment of the parameter textures.

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include <Imath/half.h>

#include "lobe/btf/TexelStore.h"
#include "lobe/export/ExportModel.h"

namespace lobe::exports {

using Eigen::MatrixXd;
using Eigen::Vector2d;
using Eigen::Vector3d;

inline double roundTo(Precision p, double v) {
  return p == Precision::Half ? double(float(Imath::half(float(v)))) : double(float(v));
}

// rho^ (K x 3) of one texel: Eq. (8) as G mu.
inline MatrixXd rhoHat(const ParameterLayout& L, const double* x, const Sampling& S) {
  MatrixXd mu(L.J, 3);
  for (int j = 0; j < L.J; ++j)
    for (int c = 0; c < 3; ++c) mu(j, c) = x[L.mu(j, c)];
  return lobeValues(L, x, S) * mu;
}

// Error sums of a over b (K x 3 each, weighted by w_k).
inline void addSums(const MatrixXd& a, const MatrixXd& b, const Sampling& S, double& err,
                    double& ref) {
  for (int k = 0; k < int(a.rows()); ++k) {
    const double w = S.weight(k);
    err += w * (a.row(k) - b.row(k)).squaredNorm();
    ref += w * b.row(k).squaredNorm();
  }
}

inline double percent(double err, double ref) {
  if (ref <= 0) return err > 0 ? 100.0 : 0.0;  // docs/MODEL.md: black texels never divide by zero
  return 100.0 * err / ref;
}

inline MatrixXd inputTexel(const TexelStore& store, int t) {
  std::vector<float> y(store.stride());
  store.abrdf(t, y.data());
  MatrixXd m(store.pairCount(), 3);
  for (int k = 0; k < store.pairCount(); ++k)
    for (int c = 0; c < 3; ++c) m(k, c) = y[std::size_t(k) * 3 + std::size_t(c)];
  return m;
}

// Angle between two 2-vectors (pi when either is zero: no direction to agree with).
inline double angle2(const Vector2d& a, const Vector2d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na <= 0 || nb <= 0) return M_PI;
  return std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0));
}

// Assigns slots to every parameter whose source is not a constant
// (ExportModel.cpp).
void assignSlots(ExportModel& m, const std::vector<char>& greyLobe);

}  // namespace lobe::exports
