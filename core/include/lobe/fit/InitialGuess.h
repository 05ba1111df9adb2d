#pragma once
// Initial parameters of one texel (section 6.1).
//
// The alphas follow the paper: halfway (1,1), light (1,0), view (0,1), and
// random pairs for variates beyond the third. Centres, bandwidths and
// coefficients come from a greedy matching pursuit over candidate lobes: each
// step scores lobes centred on the psi directions of the largest residuals
// (and on the normal, for broad lobes) over a grid of bandwidths, keeps the one
// that explains most residual energy, and re-solves all mu by least squares.

#include <cstdint>
#include <vector>

#include "lobe/fit/FitSettings.h"

namespace lobe {

class Btf;

// The alphas of section 6.1 for restart r: the first three fixed, the rest
// random from (seed, r). Shared by all texels so that neighbours stay coherent.
std::vector<double> initialAlphas(int Np, std::uint64_t seed, int restart);

// Writes layout.size() numbers for texel t into x. bMax bounds |mu| (section 7.2).
void initialGuess(const Btf& btf, int texel, const FitSettings& settings,
                  const std::vector<double>& alphas, double bMax, double* x);

// Incremental J (section 7.1: "increase J if the error is large"): copies the
// from.J lobes of x and appends the candidate lobe that best explains the
// residual of that model, writing {from.J + 1, from.Np} numbers to out.
void appendGreedyLobe(const Btf& btf, int texel, const ParameterLayout& from, const double* x,
                      const FitSettings& settings, double bMax, double* out);

}  // namespace lobe
