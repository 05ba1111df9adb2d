#pragma once
// Lobe correspondence across texels. The model of Eq. (8) is a sum over lobes,
// so any permutation of a texel's J lobes gives the same rho^; but the
// smoothness terms (Eq. 16-19), the blend of Eq. (14) and filtered rendering
// (section 6.3, parameters filtered before reconstruction) all compare lobe j
// of one texel with lobe j of another. These functions put a texel's lobes
// into the order of a reference texel (its parent, a neighbour) by a minimum-
// cost assignment, so that lobe j describes the same feature wherever it can.

#include <vector>

#include "lobe/model/ParameterLayout.h"

namespace lobe {

// Cost of putting lobe `a` of x in the slot of lobe `b` of ref:
//   sum_n || lambda_a,n xi^_a,n - lambda_b,n xi^_b,n ||^2 / s_lambda
//   + || mu_a - mu_b ||^2 / s_mu,
// the Eq. (19) term (centre and bandwidth together: a broad lobe's centre
// hardly matters, a sharp one's does) plus the Eq. (16) term, each divided by
// the reference's mean per-lobe size (s_lambda = mean_j sum_n lambda^2 + 1,
// s_mu = mean_j ||mu_j||^2, floored) so that neither dominates by its units.
// Returns the J x J matrix, row a (lobe of x), column b (slot of ref).
std::vector<double> lobeMatchCosts(const ParameterLayout& L, const double* ref, const double* x);

// Minimum-cost assignment of a square n x n cost matrix (row-major), by the
// Hungarian method with potentials (O(n^3)). Returns column of each row.
std::vector<int> minimumCostAssignment(const std::vector<double>& cost, int n);

// slot[b] = the lobe of x that goes into slot b, by the assignment above.
std::vector<int> matchLobes(const ParameterLayout& L, const double* ref, const double* x);

// Reorders the lobes of x in place: new lobe b = old lobe slot[b] (mu, centres
// and bandwidths move together; the alphas belong to the texel and stay).
void permuteLobes(const ParameterLayout& L, const std::vector<int>& slot, double* x);

// Both: puts x's lobes into ref's order. Returns true if the order changed.
bool alignLobes(const ParameterLayout& L, const double* ref, double* x);

// The energy of lobe j of one texel's x: sum_c mu_jc prod_n (1 - e^(-2 lambda_jn)) /
// lambda_jn, the integral of Eq. (4) over the sphere in each variate, up to a
// factor 2 pi per variate (a lobe's reflected energy under unit light).
double lobeEnergy(const ParameterLayout& L, const double* x, int j);

// One order for every texel of `params` (texel-major, L.size() per texel): slot[b]
// = the lobe with the b-th largest mean energy, ties by index. A single
// permutation keeps lobe j of a texel lobe j of its neighbours.
std::vector<int> energyOrder(const ParameterLayout& L, const std::vector<double>& params);

}  // namespace lobe
