#pragma once
// From an error budget to model constants: `lobe fit --target-se P` picks J, Np
// and the parameterization instead of the user (the manual tuning of section 7.1,
// which the paper lists as a limitation).
//
// Trials are cheap fits of a stratified sample of the finest level's texels,
// fitted independently (no smoothness). The hierarchical fit that follows is
// coupled by Eq. (15)-(20) and ends above an independent fit (the paper's Fig. 7:
// 0.59 % independent against 0.81 % hierarchical), so the trials must meet
// margin x P; `lobe fit` then grows J on the real fit if it still misses.

#include <vector>

#include "lobe/fit/FitSettings.h"
#include "lobe/fit/GradientBackend.h"

namespace lobe {

class TexelStore;

struct SelectionLimits {
  int maxLobes = 32;
  int maxVariates = 4;
  // The hierarchy's loss against independent fits: trials aim at margin x target.
  // Measured on the default sample: J = 8 trials 3.74 %, the hierarchical fit
  // 8.41 % (2.2x). 0.5 starts close; a fit that still misses grows J (`lobe fit`).
  double margin = 0.5;
  int trialTexels = 36;
};

struct SelectionTrial {
  int lobes = 0, variates = 0;
  Parameterization parameterization = Parameterization::Optimized;
  double seRatioPercent = 0.0;  // over the trial texels
  double seconds = 0.0;
  bool meets = false;  // seRatioPercent <= margin x target
};

struct ModelChoice {
  FitSettings settings;      // the base settings with J, Np and parameterization chosen
  bool meetsTarget = false;  // some trial met margin x target within the limits
  double trialSeRatioPercent = 0.0;
  // Without a match: the trial error expected at maxLobes (measured there, or
  // extrapolated from the last doubling's improvement).
  double projectedSeRatioPercent = 0.0;
  std::vector<SelectionTrial> trials;  // in the order they ran
};

// Searches, cheapest first in stored numbers per texel (storedCount, less the
// alphas when they are fixed): J by doubling then bisection at Np = 3 optimized,
// giving up early when the error's fall per doubling cannot reach the target by
// maxLobes; then, at that J, fixed alphas and Np = 2; more variates (up to
// maxVariates) only if maxLobes nearly suffices. Without a configuration that
// meets the target, the best one tried is returned with meetsTarget false. `inputMax` = max |value|
// of the whole input (section 7.2's b_max).
ModelChoice chooseModel(const TexelStore& finest, double targetSePercent, const FitSettings& base,
                        const SelectionLimits& limits, GradientBackend& backend, double inputMax);

// Numbers stored per texel by a configuration (fixed alphas are shader constants).
int storedNumbers(int lobes, int variates, Parameterization p);

}  // namespace lobe
