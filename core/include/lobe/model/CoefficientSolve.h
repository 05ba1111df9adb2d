#pragma once
// The coefficients mu of Eq. (8) given the lobe products: rho^ = G mu is linear
// in mu, so for fixed centres, bandwidths and alphas mu is the weighted least
// squares solution of the normal equations
//
//   A mu_c = B_c,   A = G^T W G (J x J),   B = G^T W rho (J x 3),
//
// one right-hand side per channel c. Every solve of mu in the project goes
// through solveCoefficients: the fit's exact mu block, the greedy and the
// paper's initial guesses, and the export's refit of stored lobes.

#include <Eigen/Core>
#include <limits>

namespace lobe::model {

struct CoefficientSystem {
  Eigen::MatrixXd A;  // J x J
  Eigen::MatrixXd B;  // J x C
};

// A = G^T W G and B = G^T W T for the K x J products G, the K pair weights w
// (empty: all 1) and the K x C targets T.
CoefficientSystem coefficientSystem(const Eigen::Ref<const Eigen::MatrixXd>& G,
                                    const Eigen::Ref<const Eigen::VectorXd>& w,
                                    const Eigen::Ref<const Eigen::MatrixXd>& T);

// argmin_mu sum_c mu_c^T A mu_c - 2 B_c . mu_c with A + ridge * mean(diag A) I,
// within |mu| <= bound. The ridge keeps coincident or vanishing lobes solvable;
// each caller names the size it needs. Inside the box this is one LDLT solve;
// if the unbounded solution leaves it, each channel is the exact box-constrained
// minimum (L-BFGS-B, a convex problem). A non-finite solution becomes 0.
Eigen::MatrixXd solveCoefficients(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                  const Eigen::Ref<const Eigen::MatrixXd>& B, double ridge,
                                  double bound = std::numeric_limits<double>::infinity());

// The same within lower <= mu <= upper (lower = 0: non-negative coefficients,
// FitSettings::editable).
Eigen::MatrixXd solveCoefficients(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                  const Eigen::Ref<const Eigen::MatrixXd>& B, double ridge,
                                  double lower, double upper);

}  // namespace lobe::model
