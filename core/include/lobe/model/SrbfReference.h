#pragma once
// The scalar reference implementation of the SRBF model, in double.
// Written to read like docs/MODEL.md, not to be fast: every other evaluation
// (the float CPU kernel, the GL shaders) is tested against it.

#include <Eigen/Core>

#include "lobe/model/ParameterLayout.h"

namespace lobe {
class Sampling;
}

namespace lobe::model {

// Eq. (12) with the continuous guard of ModelConstants.h.
Eigen::Vector3d psi(double alpha1, double alpha2, const Eigen::Vector3d& l,
                    const Eigen::Vector3d& v);

// rho^(l, v) of Eq. (8)/(11) for the three channels: sum_j mu_j prod_n G(psi_n . xi_jn |
// lambda_jn), with G of Eq. (1) and the product of Eq. (4).
Eigen::Vector3d evaluate(const ParameterLayout& layout, const double* x, const Eigen::Vector3d& l,
                         const Eigen::Vector3d& v);

// E_err of Eq. (10): sum_k w_k ||rho(l_k, v_k) - rho^(l_k, v_k)||^2 over the K pairs of
// `sampling`; rho is K x 3 (pair-major, channel fastest). If grad is not null it
// receives dE/dx for every parameter (layout.size() entries).
double objective(const ParameterLayout& layout, const double* x, const Sampling& sampling,
                 const float* rho, double* grad);

}  // namespace lobe::model
