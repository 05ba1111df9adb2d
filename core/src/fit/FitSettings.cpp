#include "lobe/fit/FitSettings.h"

#include "lobe/util/Error.h"

namespace lobe {

void FitSettings::validate() const {
  auto fail = [](const std::string& m) { throw InputError(m); };
  if (lobes < 1 || lobes > 64) fail("--lobes must be in 1..64, got " + std::to_string(lobes));
  if (variates < 1 || variates > 8)
    fail("--variates must be in 1..8, got " + std::to_string(variates));
  if (parameterization == Parameterization::Fixed && variates > 3)
    fail(
        "--param fixed uses the halfway, light and view directions: --variates must be 1..3, got " +
        std::to_string(variates));
  if (!(lambdaLower() < lambdaMax))
    fail("bandwidth bounds must satisfy --lambda-min < --lambda-max, got " +
         std::to_string(lambdaLower()) + " and " + std::to_string(lambdaMax));
  // The exponent lambda (d - 1) of a negative bandwidth grows to -2 lambda and
  // is capped (ModelConstants.h); below -4096 nothing is left to resolve.
  if (!(lambdaMin >= -4096.0)) fail("--lambda-min must be at least -4096");
  // Positive bandwidths only sharpen a lobe (the exponent lambda (d - 1) stays
  // <= 0), so a large upper bound cannot overflow; 4096 is far beyond any
  // highlight a 81 x 81 or 151 x 151 sampling resolves.
  if (!(lambdaMax <= 4096.0)) fail("--lambda-max must be at most 4096");
  if (maxRounds < 0 || blockIterations < 1)
    fail("rounds must be >= 0 and block iterations positive");
}

std::string toString(Parameterization p) {
  return p == Parameterization::Optimized ? "optimized" : "fixed";
}

Parameterization parseParameterization(const std::string& s) {
  if (s == "optimized") return Parameterization::Optimized;
  if (s == "fixed") return Parameterization::Fixed;
  throw InputError("--param must be optimized or fixed, got '" + s + "'");
}

}  // namespace lobe
