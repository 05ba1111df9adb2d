#pragma once
// Initial parameters of one texel (section 6.1).
//
// The alphas follow the paper: halfway (1,1), light (1,0), view (0,1), and
// random pairs for variates beyond the third. Centres, bandwidths and
// coefficients come from FitSettings::initialGuess:
//
// Greedy (default): a matching pursuit over candidate lobes: each step scores
// lobes centred on the psi directions of the largest residuals (and on the
// normal, for broad lobes) over a grid of bandwidths, keeps the one that
// explains most residual energy, and re-solves all mu by least squares.
//
// Paper: the variate-at-a-time scheme of section 6.1 on the light x view grid.
// Stage 1 treats the data as nV functions of the light, one per view, and fits
// them with J terms whose centres and bandwidths are shared by all views while
// the RGB coefficients are per view; a term is the product of a lobe's
// light-dependent factors (halfway and light). Stage 2 fits each term's
// per-view coefficients, now a function of the view, with view factors: one per
// term, or factors shared by all terms cut back to J products, whichever fits
// better. The same is run grouped by light, and the better order kept. Extra
// variates start flat; mu comes from bounded least squares over all pairs, and
// stage 2 is redone twice against the full model (backfitting). Deterministic.
// core/src/fit/PaperInitialGuess.cpp lists where this departs from the paper.

#include <cstdint>
#include <vector>

#include "lobe/fit/FitSettings.h"

namespace lobe {

class Btf;

// The alphas of section 6.1 for restart r: the first three fixed, the rest
// random from (seed, r). Shared by all texels so that neighbours stay coherent.
std::vector<double> initialAlphas(int Np, std::uint64_t seed, int restart);

// Writes layout.size() numbers for texel t into x, by settings.initialGuess. Within
// section 7.2's bounds: |mu| <= bMax, lambda in [lambdaMin, lambdaMax], the given
// alphas; centres are unit vectors. Finite for black texels.
void initialGuess(const Btf& btf, int texel, const FitSettings& settings,
                  const std::vector<double>& alphas, double bMax, double* x);

// Incremental J (section 7.1: "increase J if the error is large"): copies the
// from.J lobes of x and appends the candidate lobe that best explains the
// residual of that model, writing {from.J + 1, from.Np} numbers to out.
void appendGreedyLobe(const Btf& btf, int texel, const ParameterLayout& from, const double* x,
                      const FitSettings& settings, double bMax, double* out);

}  // namespace lobe
