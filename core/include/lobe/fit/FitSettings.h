#pragma once
// User-facing settings of a per-texel fit (section 6.2, bounds of section 7.2).
// Invalid settings are rejected where they enter: validate() throws InputError.

#include <algorithm>
#include <cstdint>
#include <string>

#include "lobe/model/ParameterLayout.h"

namespace lobe {

enum class Parameterization { Optimized, Fixed };
enum class InitialGuessMethod { Greedy, Paper };
enum class MuSolve { Exact, Lbfgsb };
// AllAtOnce: the greedy initial guess places all J lobes, then one optimisation.
// Incremental: lobes are added one at a time to the optimised fit of the previous
// J and refitted (section 7.1's incremental J), slower but far less prone to
// local minima.
enum class LobeGrowth { AllAtOnce, Incremental };

struct FitSettings {
  int lobes = 8;     // J
  int variates = 3;  // Np
  Parameterization parameterization = Parameterization::Optimized;
  InitialGuessMethod initialGuess = InitialGuessMethod::Greedy;

  // Section 6.2 allows the mu block as exact (bounded) linear least squares;
  // Lbfgsb keeps the pure L-BFGS-B path of the paper.
  MuSolve muSolve = MuSolve::Exact;
  LobeGrowth growth = LobeGrowth::AllAtOnce;
  int maxRounds = 2;             // alternation rounds (mu, xi, lambda, alpha)
  double roundTolerance = 1e-4;  // stop when E falls by less than this fraction in a round
  int blockIterations = 10;      // L-BFGS-B iterations per block and round
  // After the alternation, all blocks together (our addition, measured in docs/BENCHMARKS.md).
  int jointIterations = 150;
  // Lobe replacement passes after the fit (TexelFitter::replaceLobes): escapes
  // local minima where a lobe sits in a poor place; each pass costs J joint solves.
  int replacementPasses = 0;
  // Levenberg-Marquardt iterations after everything else (TexelFitter::polish).
  // Default 20: on the 8x8 default sample it took the SE ratio from 7.33 % to
  // 6.20 % for twice the time (docs/BENCHMARKS.md).
  int lmIterations = 20;
  int restarts = 3;  // level-0 style restarts with random extra alphas if Np > 3

  // Section 7.2 bounds: mu in [-b_max, b_max] (b_max = max |input|), bandwidths, alphas.
  // muBoundScale multiplies b_max. The paper's 1 assumes each lobe peaks on a
  // measured pair; a lobe whose peak falls between pairs, or that overlaps
  // others, needs a larger coefficient than any sample (seen in the recovery
  // tests: truth mu of 0.93 with b_max = 0.55). 4 keeps the bound's purpose,
  // stopping runaway coefficients, without cutting off such lobes.
  double muBoundScale = 4.0;
  double lambdaMin = -32.0;
  double lambdaMax = 32.0;
  double alphaBound = 1.0;

  // Editable fits (`lobe fit --editable`): every lobe physical and readable, at
  // some cost in SE ratio (docs/BENCHMARKS.md): mu >= 0 in every channel,
  // bandwidths >= kEditableLambdaFloor (no lobe grows away from its centre),
  // centres on the upper hemisphere (z >= 0) of their variate, and lobe j the
  // j-th largest by its mean energy over the texture (energyOrder, applied by FitJob).
  bool editable = false;
  static constexpr double kEditableLambdaFloor = 0.1;
  // The lower bound of every mu for a texel bound of bMax (section 7.2: -bMax).
  double muLower(double bMax) const { return editable ? 0.0 : -bMax; }
  // The lower bandwidth bound in effect (lambdaMin, raised to the floor when editable).
  double lambdaLower() const {
    return editable ? std::max(lambdaMin, kEditableLambdaFloor) : lambdaMin;
  }

  // L-BFGS-B corrections. 20 rather than the customary 5: the recovery tests
  // converged about twice as far in the same iterations with 20 than with 6, and
  // the solver's own cost stays negligible beside one evaluation of E.
  int lbfgsMemory = 20;
  std::uint64_t seed = 1;

  ParameterLayout layout() const { return {lobes, variates}; }
  void validate() const;  // throws InputError naming the setting
};

std::string toString(Parameterization p);
Parameterization parseParameterization(const std::string& s);  // throws InputError

}  // namespace lobe
