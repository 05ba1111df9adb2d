#pragma once
// An extra term added to a texel's objective, E = E_err + E_addl (Eq. 9): the
// hierarchy's spatial smoothness (Eq. 15-20) is one. TexelFitter adds it to
// every L-BFGS-B evaluation and to the exact mu solve, whose normal equations
// stay linear because E_mu is quadratic in mu (Eq. 16).

#include "lobe/model/ParameterLayout.h"

namespace lobe {

class TexelPrior {
 public:
  virtual ~TexelPrior() = default;
  // E_addl of `texel` at x (layout.size() numbers, centres unnormalised).
  // If g is not null, adds dE_addl/dx into g for the blocks in `blocks`.
  virtual double evaluate(const ParameterLayout& layout, int texel, const double* x, double* g,
                          BlockMask blocks) const = 0;
  // The mu part as normal equations: E_addl(mu) = sum_c mu_c^T D mu_c - 2 r_c . mu_c + const,
  // with D = diag(d). Adds d (J numbers) into the diagonal of A (J x J, row
  // major) and r (J x 3, row major) into B, matching MuSystemItem's A and B.
  virtual void addMuSystem(const ParameterLayout& layout, int texel, double* A,
                           double* B) const = 0;
  // Adds the diagonal of the Hessian of E_addl, d^2 E_addl / dx_i^2, into
  // hdiag (layout.size() numbers), for the Levenberg-Marquardt polish. This
  // default forms it by central differences of the analytic gradient (2 n
  // evaluations); a prior that knows it in closed form overrides it.
  virtual void addHessianDiagonal(const ParameterLayout& layout, int texel, const double* x,
                                  double* hdiag) const;
};

}  // namespace lobe
