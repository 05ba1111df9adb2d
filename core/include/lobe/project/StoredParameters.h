#pragma once
// The parameters a project keeps: every number a half float (section 7.1's
// storage, quantiseToHalf). Rounding the centres, bandwidths and alphas moves
// the lobe products, and coefficients that cancel (mu of -11.8 and +12.2 on one
// texel) turn half's relative 2^-11 into a large error of rho^. Eq. (8) is
// linear in mu, so mu is solved again for the rounded products, one coefficient
// rounded at a time with the others re-solved (sequential rounding); a texel
// keeps that only where its E_err (Eq. 10) is below plain rounding's.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "lobe/fit/FitSettings.h"
#include "lobe/fit/GradientBackend.h"
#include "lobe/metrics/Metrics.h"

namespace lobe {

class TexelStore;

// The largest finite half float.
constexpr double kHalfMax = 65504.0;

// The nearest half-float value; finite numbers beyond half's range take its
// largest finite value (+-65504) instead of infinity (quantiseToHalf rounds so).
double roundToHalf(double v);

struct StoredParameters {
  std::vector<double> params;  // half-exact: quantiseToHalf(layout, params) == params
  std::vector<double> errors;  // E_err per texel of `params`, through the backend
  metrics::ErrorSums sums;     // the same against the store, as levelErrorSums
  int resolved = 0;            // texels that kept the mu of the sequential rounding
};

// `params` (one vector of settings.layout().size() per texel of `store`) as kept,
// band by band (bandTexels texels at most in memory), with the mu bounds of the
// fit (section 7.2: FitSettings::muLower, muBoundScale x inputMax).
StoredParameters storeAsHalf(const TexelStore& store, const FitSettings& settings,
                             const std::vector<double>& params, GradientBackend& backend,
                             double inputMax, std::size_t bandTexels = 8192);

// mu (J x C) for the products of A = G^T W G, B = G^T W T (model/CoefficientSolve.h),
// every entry half-exact: the bounded solve, then per step the largest remaining
// lobe's coefficients rounded and the rest solved again given the rounded ones.
Eigen::MatrixXd sequentialHalfCoefficients(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                           double lower, double upper);

}  // namespace lobe
