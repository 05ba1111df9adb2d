#pragma once
// The Gauss-Newton normal equations of E_err (Eq. 10) for one texel: H = J^T J
// and g = J^T r over the free parameters, with J the Jacobian of the weighted
// residuals sqrt(w_k) (rho^ - rho) in every channel. Used by the
// Levenberg-Marquardt polish of TexelFitter, whose end-game convergence on
// these zero-or-small-residual problems is far faster than L-BFGS-B's.

#include <Eigen/Core>
#include <span>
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

// J^T J in the structured form both assemblies form (GaussNewtonSystem.cpp: the
// double one above, CpuGaussNewtonKernel.h: the backend's SIMD one), sums over the
// pairs of the subsample. Per pair, d is the lobe-local row per unit mu (per lobe,
// per variate the centre's 3 entries, then the bandwidth), G the lobe values
// sqrt(w) G_j of Eq. (4), a_c the alpha row of channel c.
struct GaussNewtonBlocks {
  Eigen::MatrixXd SDD;         // 4 Np J square: sum d d^T
  Eigen::MatrixXd GG;          // J x J: sum G G^T
  Eigen::MatrixXd GD;          // J x 4 Np J: sum G d^T
  Eigen::MatrixXd AA;          // 2 Np square: sum_c sum a_c a_c^T
  Eigen::MatrixXd AD;          // 2 Np x 4 Np J: column block j is sum_c mu_jc sum a_c d_j^T
  Eigen::MatrixXd AG;          // 2 Np x 3 J: column 3 j + c is sum a_c G_j
  void resize(int J, int Np);  // to the layout's sizes, zero
};

// The free rows and columns of J^T J from its blocks, times the stride (the
// subsample stands for all pairs): H is free.size()^2, column major (symmetric).
void gaussNewtonFromBlocks(const ParameterLayout& layout, const double* x,
                           const GaussNewtonBlocks& blocks, int stride, std::span<const int> free,
                           double* H);

}  // namespace lobe
