#pragma once
// The Gauss-Newton normal equations of E_err (Eq. 10) for one texel: H = J^T J
// and g = J^T r over the free parameters, with J the Jacobian of the weighted
// residuals sqrt(w_k) (rho^ - rho) in every channel. Used by the
// Levenberg-Marquardt polish of TexelFitter, whose end-game convergence on
// these zero-or-small-residual problems is far faster than L-BFGS-B's.

#include <Eigen/Core>
#include <vector>

#include "lobe/model/ParameterLayout.h"

namespace lobe {

class Btf;

// free: indices into the layout of the parameters to differentiate (sorted).
// Returns E_err at x; H is free.size()^2, g is free.size().
// hessianStride s > 1: H from every s-th pair only, times s (a subsampled
// Gauss-Newton matrix, s times cheaper to form); E and g stay exact over all pairs.
double gaussNewtonSystem(const Btf& btf, int texel, const ParameterLayout& layout, const double* x,
                         const std::vector<int>& free, Eigen::MatrixXd& H, Eigen::VectorXd& g,
                         int hessianStride = 1);

// H alone, the same matrix as gaussNewtonSystem's with the same stride, from the
// subsampled pairs only: about s times cheaper, for a polish that takes E and g
// from the GradientBackend's kernel instead.
void gaussNewtonMatrix(const Btf& btf, int texel, const ParameterLayout& layout, const double* x,
                       const std::vector<int>& free, Eigen::MatrixXd& H, int hessianStride);

}  // namespace lobe
