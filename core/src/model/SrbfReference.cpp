#include "lobe/model/SrbfReference.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "lobe/btf/Sampling.h"
#include "lobe/model/LobeProduct.h"
#include "lobe/model/ModelConstants.h"

namespace lobe::model {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Vector3d psi(double alpha1, double alpha2, const Vector3d& l, const Vector3d& v) {
  const Vector3d u = alpha1 * l + alpha2 * v;  // Eq. (12)
  return u / std::sqrt(u.squaredNorm() + kPsiEpsilon * kPsiEpsilon);
}

Vector3d evaluate(const ParameterLayout& layout, const double* x, const Vector3d& l,
                  const Vector3d& v) {
  std::vector<Vector3d> psis(layout.Np);
  for (int n = 0; n < layout.Np; ++n)
    psis[n] = psi(x[layout.alpha(n, 0)], x[layout.alpha(n, 1)], l, v);
  const UnitCentres xi(layout, x);
  std::vector<double> G(layout.J);
  lobeProducts(layout, x, xi, psis.data(), G.data());  // Eq. (1), (4)
  Vector3d rho = Vector3d::Zero();
  for (int j = 0; j < layout.J; ++j)
    for (int c = 0; c < 3; ++c) rho[c] += x[layout.mu(j, c)] * G[j];  // Eq. (8)/(11)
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
  const UnitCentres xi(layout, x);
  std::vector<double> G(J);
  std::vector<char> capped(static_cast<std::size_t>(J));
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
    lobeProducts(layout, x, xi, psis.data(), G.data(), capped.data());  // Eq. (1), (4)
    for (int j = 0; j < J; ++j)
      for (int c = 0; c < 3; ++c) model[c] += x[layout.mu(j, c)] * G[j];
    const Vector3d residual = model - Vector3d(rho[3 * k], rho[3 * k + 1], rho[3 * k + 2]);
    E += w * residual.squaredNorm();  // Eq. (10)
    if (!grad) continue;

    // dE/drho^_c = 2 w r_c.
    const Vector3d dEdModel = 2.0 * w * residual;
    std::vector<Vector3d> dEdPsi(Np, Vector3d::Zero());
    for (int j = 0; j < J; ++j) {
      for (int c = 0; c < 3; ++c) grad[layout.mu(j, c)] += dEdModel[c] * G[j];
      if (capped[j]) continue;
      double dEdG = 0.0;
      for (int c = 0; c < 3; ++c) dEdG += dEdModel[c] * x[layout.mu(j, c)];
      const double dEdExponent = dEdG * G[j];
      for (int n = 0; n < Np; ++n) {
        const Vector3d& xiHat = xi.hat(j, n);
        const double lambda = x[layout.lambda(j, n)];
        const double d = psis[n].dot(xiHat);
        grad[layout.lambda(j, n)] += dEdExponent * (d - 1.0);
        // d(psi . xi/|xi|)/dxi = (I - xiHat xiHat^T) psi / |xi|.
        const Vector3d dDdXi = (psis[n] - xiHat * d) * xi.invNorm(j, n);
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
