#include "lobe/model/SrbfReference.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "lobe/btf/Sampling.h"
#include "lobe/model/ModelConstants.h"

namespace lobe::model {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d centre(const ParameterLayout& layout, const double* x, int j, int n) {
  return Vector3d(x[layout.xi(j, n)], x[layout.xi(j, n) + 1], x[layout.xi(j, n) + 2]);
}

// One lobe's product of Eq. (4), as the capped exponent and its value.
struct LobeValue {
  double exponent;
  bool capped;
  double G;
};

LobeValue lobeValue(const ParameterLayout& layout, const double* x, int j,
                    const std::vector<Vector3d>& psis) {
  double e = 0.0;
  for (int n = 0; n < layout.Np; ++n) {
    const Vector3d xi = centre(layout, x, j, n);
    const double norm = std::max(xi.norm(), kCentreNormMin);
    const double d = std::clamp(psis[n].dot(xi) / norm, -1.0, 1.0);
    e += x[layout.lambda(j, n)] * (d - 1.0);  // Eq. (1), summed as in Eq. (4)
  }
  const bool capped = e > kExponentMax;
  e = std::min(e, kExponentMax);
  return {e, capped, std::exp(e)};
}

}  // namespace

Vector3d psi(double alpha1, double alpha2, const Vector3d& l, const Vector3d& v) {
  const Vector3d u = alpha1 * l + alpha2 * v;  // Eq. (12)
  return u / std::sqrt(u.squaredNorm() + kPsiEpsilon * kPsiEpsilon);
}

Vector3d evaluate(const ParameterLayout& layout, const double* x, const Vector3d& l,
                  const Vector3d& v) {
  std::vector<Vector3d> psis(layout.Np);
  for (int n = 0; n < layout.Np; ++n)
    psis[n] = psi(x[layout.alpha(n, 0)], x[layout.alpha(n, 1)], l, v);
  Vector3d rho = Vector3d::Zero();
  for (int j = 0; j < layout.J; ++j) {
    const double G = lobeValue(layout, x, j, psis).G;
    for (int c = 0; c < 3; ++c) rho[c] += x[layout.mu(j, c)] * G;  // Eq. (8)/(11)
  }
  return rho;
}

double objective(const ParameterLayout& layout, const double* x, const Sampling& sampling,
                 const float* rho, double* grad) {
  const int K = sampling.pairCount();
  const int J = layout.J;
  const int Np = layout.Np;
  if (grad) std::fill(grad, grad + layout.size(), 0.0);

  std::vector<Vector3d> psis(Np);
  std::vector<Vector3d> us(Np);
  std::vector<LobeValue> lobes(J);
  double E = 0.0;
  for (int k = 0; k < K; ++k) {
    const Vector3d& l = sampling.light(k).w;
    const Vector3d& v = sampling.view(k).w;
    const double w = sampling.weight(k);
    for (int n = 0; n < Np; ++n) {
      us[n] = x[layout.alpha(n, 0)] * l + x[layout.alpha(n, 1)] * v;
      psis[n] = psi(x[layout.alpha(n, 0)], x[layout.alpha(n, 1)], l, v);
    }
    Vector3d model = Vector3d::Zero();
    for (int j = 0; j < J; ++j) {
      lobes[j] = lobeValue(layout, x, j, psis);
      for (int c = 0; c < 3; ++c) model[c] += x[layout.mu(j, c)] * lobes[j].G;
    }
    const Vector3d residual = model - Vector3d(rho[3 * k], rho[3 * k + 1], rho[3 * k + 2]);
    E += w * residual.squaredNorm();  // Eq. (10)
    if (!grad) continue;

    // dE/drho^_c = 2 w r_c.
    const Vector3d dEdModel = 2.0 * w * residual;
    std::vector<Vector3d> dEdPsi(Np, Vector3d::Zero());
    for (int j = 0; j < J; ++j) {
      for (int c = 0; c < 3; ++c) grad[layout.mu(j, c)] += dEdModel[c] * lobes[j].G;
      if (lobes[j].capped) continue;
      double dEdG = 0.0;
      for (int c = 0; c < 3; ++c) dEdG += dEdModel[c] * x[layout.mu(j, c)];
      const double dEdExponent = dEdG * lobes[j].G;
      for (int n = 0; n < Np; ++n) {
        const Vector3d xi = centre(layout, x, j, n);
        const double norm = std::max(xi.norm(), kCentreNormMin);
        const Vector3d xiHat = xi / norm;
        const double lambda = x[layout.lambda(j, n)];
        const double d = psis[n].dot(xiHat);
        grad[layout.lambda(j, n)] += dEdExponent * (d - 1.0);
        // d(psi . xi/|xi|)/dxi = (I - xiHat xiHat^T) psi / |xi|.
        const Vector3d dDdXi = (psis[n] - xiHat * d) / norm;
        for (int a = 0; a < 3; ++a) grad[layout.xi(j, n) + a] += dEdExponent * lambda * dDdXi[a];
        dEdPsi[n] += dEdExponent * lambda * xiHat;
      }
    }
    for (int n = 0; n < Np; ++n) {
      // psi = u / s, s = sqrt(|u|^2 + eps^2): dpsi/du = (I - psi psi^T |u|^2 / s^2 ... ) / s,
      // written out without simplification: I / s - u u^T / s^3.
      const double s = std::sqrt(us[n].squaredNorm() + kPsiEpsilon * kPsiEpsilon);
      const Matrix3d dPsiDu = Matrix3d::Identity() / s - us[n] * us[n].transpose() / (s * s * s);
      const Vector3d dEdU = dPsiDu.transpose() * dEdPsi[n];
      grad[layout.alpha(n, 0)] += dEdU.dot(l);
      grad[layout.alpha(n, 1)] += dEdU.dot(v);
    }
  }
  return E;
}

}  // namespace lobe::model
