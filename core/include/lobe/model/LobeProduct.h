#pragma once
// The lobe products of Eq. (4) in double: the one scalar evaluation that the
// reference (SrbfReference.h), the Gauss-Newton system, the initial guesses and
// the export's coefficient refit share. The vectorised kernel
// (CpuGradientBackend) and the shaders compute the same expression in float and
// are tested against it.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <vector>

#include "lobe/model/ModelConstants.h"
#include "lobe/model/ParameterLayout.h"

namespace lobe::model {

// psi . xiHat - 1 of Eq. (1) for a unit centre xiHat, the dot product clamped to
// [-1, 1] so that rounding never lifts a lobe above its peak.
inline double cosineMinusOne(const Eigen::Vector3d& psi, const Eigen::Vector3d& xiHat) {
  return std::clamp(psi.dot(xiHat), -1.0, 1.0) - 1.0;
}

// The same for the psi of many pairs at once, given as arrays of their x, y and z.
template <class Array>
auto cosinesMinusOne(const Array& px, const Array& py, const Array& pz,
                     const Eigen::Vector3d& xiHat) {
  return (px * xiHat.x() + py * xiHat.y() + pz * xiHat.z()).max(-1.0).min(1.0) - 1.0;
}

// Eq. (1) in the exponent for one variate: lambda (psi . xiHat - 1).
inline double variateExponent(double lambda, const Eigen::Vector3d& psi,
                              const Eigen::Vector3d& xiHat) {
  return lambda * cosineMinusOne(psi, xiHat);
}

// True when the summed exponent of Eq. (4) is above the cap of ModelConstants.h:
// the lobe value is then constant and has no gradient in xi, lambda and alpha.
inline bool exponentCapped(double exponent) {
  return exponent > kExponentMax;
}

// Eq. (4): the product of a lobe's factors from its summed exponent, capped.
inline double productValue(double exponent) {
  return std::exp(std::min(exponent, kExponentMax));
}

// The same for an array of exponents.
template <class Array>
auto productValues(const Array& exponents) {
  return exponents.min(kExponentMax).exp();
}

// The unit centres xi_jn / |xi_jn| of a parameter vector (centres are stored
// unnormalised, ParameterLayout.h), |xi| floored at kCentreNormMin, and 1/|xi|,
// the factor of d(xi/|xi|)/dxi = (I - xiHat xiHat^T) / |xi|.
class UnitCentres {
 public:
  UnitCentres(const ParameterLayout& L, const double* x)
      : Np_(L.Np), hat_(std::size_t(L.J * L.Np)), invNorm_(std::size_t(L.J * L.Np)) {
    for (int j = 0; j < L.J; ++j)
      for (int n = 0; n < L.Np; ++n) {
        const Eigen::Vector3d xi(x[L.xi(j, n)], x[L.xi(j, n) + 1], x[L.xi(j, n) + 2]);
        const double norm = std::max(xi.norm(), kCentreNormMin);
        hat_[index(j, n)] = xi / norm;
        invNorm_[index(j, n)] = 1.0 / norm;
      }
  }
  const Eigen::Vector3d& hat(int j, int n) const { return hat_[index(j, n)]; }
  double invNorm(int j, int n) const { return invNorm_[index(j, n)]; }

 private:
  std::size_t index(int j, int n) const { return std::size_t(j * Np_ + n); }
  int Np_;
  std::vector<Eigen::Vector3d> hat_;
  std::vector<double> invNorm_;
};

// The summed exponent of lobe j of Eq. (4) at one pair, given psi_n of Eq. (12).
inline double lobeExponent(const ParameterLayout& L, const double* x, const UnitCentres& xi,
                           const Eigen::Vector3d* psi, int j) {
  double e = 0.0;
  for (int n = 0; n < L.Np; ++n) e += variateExponent(x[L.lambda(j, n)], psi[n], xi.hat(j, n));
  return e;
}

// G_j = prod_n G(psi_n . xi_jn | lambda_jn) of Eq. (4) for all J lobes at one
// pair; capped[j] (if set) is whether lobe j's exponent was above the cap.
inline void lobeProducts(const ParameterLayout& L, const double* x, const UnitCentres& xi,
                         const Eigen::Vector3d* psi, double* G, char* capped = nullptr) {
  for (int j = 0; j < L.J; ++j) {
    const double e = lobeExponent(L, x, xi, psi, j);
    if (capped) capped[j] = exponentCapped(e);
    G[j] = productValue(e);
  }
}

}  // namespace lobe::model
