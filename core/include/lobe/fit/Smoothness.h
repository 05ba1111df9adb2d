#pragma once
// The spatial smoothness of hierarchical fitting, Eq. (15)-(20) (docs/MODEL.md,
// section 5): for texel t at level i, over its valid neighbours t' in N'_i(t),
//
//   E_addl = b_mu E_mu + b_xi E_xi + b_lambda E_lambda + b_lx E_lx + b_alpha E_alpha   (15)
//   E_mu     = sum_t' sum_j || mu_j(t) - mu_j(t') ||^2                                  (16)
//   E_xi     = sum_t' sum_j sum_n (1 - xi_jn(t) . xi_jn(t'))                            (17)
//   E_lambda = sum_t' sum_j sum_n (lambda_jn(t) - lambda_jn(t'))^2                      (18)
//   E_lx     = sum_t' sum_j sum_n || lambda_jn(t) xi_jn(t) - lambda_jn(t') xi_jn(t') ||^2   (19)
//   E_alpha  = sum_t' sum_n sum_i (alpha_in(t) - alpha_in(t'))^2                        (20)
//
// Centres are normalised before use (they are stored unnormalised, see
// ParameterLayout.h), so E_xi and E_lx see unit vectors and their gradients
// are tangent to the sphere.
//
// Scaling (section 7.1: the betas are "tuned in proportion to ||rho_t||"):
// the effective weights are
//   b_mu * W                          for E_mu (W = sum_k w_k: mu has the units of rho),
//   b * ||rho_t||^2_w                 for E_xi, E_lambda, E_lx, E_alpha (dimensionless terms),
// with ||rho_t||^2_w = sum_k w_k ||rho_t(k)||^2, the texel's E_err of the zero
// model. So the betas are relative: E_addl / E_err does not change when a
// texel is 1000x brighter, and a black texel gets no pull at all from the
// dimensionless terms (its fit is zero anyway).

#include <array>
#include <vector>

#include "lobe/fit/TexelPrior.h"

namespace lobe {

struct SmoothnessWeights {
  // b_mu, b_xi, b_lambda, b_lx, b_alpha, in the CLI's --smooth order. With the
  // hierarchy's Levenberg-Marquardt end game (--polish), 10x these keep
  // neighbouring texels' lobes blendable (docs/BENCHMARKS.md, "The end game on
  // the kernel").
  std::array<double, 5> beta{1e-4, 1e-4, 1e-6, 1e-6, 1e-4};
  bool any() const {
    for (double b : beta)
      if (b != 0.0) return true;
    return false;
  }
};

class SmoothnessPrior final : public TexelPrior {
 public:
  // `neighbours[t]` lists pointers to the parameter vectors (layout.size()
  // numbers each) of t's valid neighbours N'_i(t); `norm2[t]` = ||rho_t||^2_w;
  // `weightSum` = sum_k w_k. The pointers are read at every evaluation, so the
  // caller may update neighbour parameters between solves. Texels without
  // an entry (t >= neighbours.size() or an empty list) get E_addl = 0.
  SmoothnessPrior(SmoothnessWeights weights, std::vector<std::vector<const double*>> neighbours,
                  std::vector<double> norm2, double weightSum);

  double evaluate(const ParameterLayout& layout, int texel, const double* x, double* g,
                  BlockMask blocks) const override;
  void addMuSystem(const ParameterLayout& layout, int texel, double* A, double* B) const override;
  // In closed form: 2 b n for the quadratic terms over n neighbours, and for a
  // centre component x_a (u = xi / |xi|, v a neighbour's unit centre)
  // d^2 (u . v) / dx_a^2 = ((3 u_a^2 - 1) u . v - 2 u_a v_a) / |xi|^2.
  void addHessianDiagonal(const ParameterLayout& layout, int texel, const double* x,
                          double* hdiag) const override;

  // The five terms of Eq. (16)-(20) unweighted, for tests and reports.
  std::array<double, 5> terms(const ParameterLayout& layout, int texel, const double* x) const;

  std::vector<std::vector<const double*>>& neighbours() { return neighbours_; }

 private:
  // The effective weights of Eq. (15) for `texel` (see above).
  std::array<double, 5> effectiveBetas(int texel) const;

  SmoothnessWeights weights_;
  std::vector<std::vector<const double*>> neighbours_;
  std::vector<double> norm2_;
  double weightSum_;
};

}  // namespace lobe
