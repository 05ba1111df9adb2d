#pragma once
// The two strategies that initialGuess (lobe/fit/InitialGuess.h) dispatches to, and
// what they share; private to core/src/fit.

#include <Eigen/Core>
#include <array>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/fit/FitSettings.h"

namespace lobe {

// Residual peaks tried as lobe centres at each step, besides the normal.
constexpr int kPeakCandidates = 8;
// Bandwidths tried per searched variate; 0 (flat) lets a lobe leave a variate
// out, 32 is the section 7.2 bound; the optimiser refines from there.
constexpr std::array<double, 4> kBandwidthGrid = {0.0, 3.0, 10.0, 32.0};
// Candidates are scored on a fixed stride of about this many pairs; the
// coefficients are then solved on all pairs.
constexpr int kScoringPairs = 2048;

// v / |v|, or the normal for a (near) zero v.
inline Eigen::Vector3d safeNormalised(const Eigen::Vector3d& v) {
  const double n = v.norm();
  return n > 1e-9 ? Eigen::Vector3d(v / n) : Eigen::Vector3d::UnitZ();
}

// rho_t of `texel` as a K x 3 matrix, in the Sampling's pair order.
Eigen::MatrixXd targetOf(const Btf& btf, int texel);

// InitialGuessMethod::Greedy (GreedyInitialGuess.cpp).
void greedyInitialGuess(const Btf& btf, int texel, const FitSettings& settings,
                        const std::vector<double>& alphas, double bMax, double* x);
// InitialGuessMethod::Paper, section 6.1 (PaperInitialGuess.cpp).
void paperInitialGuess(const Btf& btf, int texel, const FitSettings& settings,
                       const std::vector<double>& alphas, double bMax, double* x);

}  // namespace lobe
