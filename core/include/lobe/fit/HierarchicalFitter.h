#pragma once
// Hierarchical fitting, section 5 (Table 1, "HierarchyOptimize"):
//
//   level 0 (the coarsest, 1x1): initial guess and Optimize, with restarts if Np > 3;
//   for each finer level i:
//     upsampling by joint least squares (Eq. 13-14) from level i-1;
//     passes of Optimize with E = E_err + E_addl (Eq. 9, 15-20) against the
//     current neighbours, until the level's E_err stops falling or the
//     maximum pass count is reached.
//
// Parallel and deterministic: a level is processed in bands of texel rows
// (bounded memory: only a band's data is in RAM), and within a band in
// (r+1)^2 colour classes, (x mod (r+1), y mod (r+1)). Texels of one class are
// never within each other's neighbour window, so a class is optimised in
// lockstep with its neighbours held fixed, and the result does not depend on
// the thread count. The order (bands top to bottom, classes in order) is fixed.
//
// `--no-hierarchy` is the paper's brute-force baseline: every texel of the
// finest level from its own initial guess.

#include <chrono>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lobe/btf/TexelStore.h"
#include "lobe/fit/FitSettings.h"
#include "lobe/fit/GradientBackend.h"
#include "lobe/fit/Smoothness.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/metrics/Metrics.h"

namespace lobe {

struct HierarchySettings {
  bool enabled = true;  // false: --no-hierarchy
  SmoothnessWeights smoothness;
  int neighbourRadius = 1;   // N'_i(t): the (2r+1)^2 window at level i
  int upsamplingRadius = 1;  // N_{i-1}(t): the (2r+1)^2 parent window of Eq. (13)
  int maxPasses = 2;
  // The finest level costs as much as all the others together (4/3 of the
  // total): its own pass limit, 0 = maxPasses.
  int finestPasses = 1;
  double passTolerance = 2e-3;  // another pass only if the level's E_err fell by more
  // Effort per pass on levels of more than fullEffortTexels texels; smaller
  // (coarse) levels are cheap and get the fit's full refine effort.
  TexelFitter::Effort fineEffort{0, 30, 0};
  // L-BFGS-B corrections on those levels: from a close start few are needed,
  // and with 20 the solver's own algebra took 16 % of a 256^2 pass.
  int fineLbfgsMemory = 6;
  int fullEffortTexels = 16;
  // Before each solve, try the neighbours' (and in pass 1 the parents')
  // parameters as starts (TexelFitter::chooseStart).
  bool candidates = true;
  // The end game (measured in docs/BENCHMARKS.md). In every pass of a level of
  // more than fullEffortTexels texels, after the solve, the polishFraction of
  // each colour class with the largest E_err get
  // polishIterations of the Levenberg-Marquardt polish on E_err + E_addl (the
  // prior included: on E_err alone the polish leaves the smooth basin and
  // filtered rendering breaks), with E, its gradient and the trial points from
  // the backend's kernel and the Gauss-Newton matrix from every
  // polishHessianStride-th pair (TexelFitter::Effort::lmOnBackend). Every texel
  // (1) by default since the matrix comes from the kernel's float lanes: a
  // 256^2 fit ends at 8.78 % in 577 s against 10.27 % in 487 s with 0.3 before
  // (docs/BENCHMARKS.md, "The end game on every texel by default").
  double polishFraction = 1.0;
  int polishIterations = 10;
  int polishHessianStride = 8;
  // In the first pass of such a level, the rescueFraction with the largest
  // E_err are also fitted from their own initial guess (section 6.1) with the
  // full per-texel effort, and keep the better fit, in the lobe order of the
  // one it replaces (alignLobes, fit/LobeCorrespondence.h). The upsampled
  // start can sit in a poorer basin than the texel's own guess; but a texel
  // in another basin breaks filter-then-reconstruct across it, so 0 by default.
  double rescueFraction = 0.0;
  bool alignLobes = true;
  std::size_t bandTexels = 8192;  // texels whose data is in memory at once

  nlohmann::json toJson() const;
  static HierarchySettings fromJson(const nlohmann::json& j);  // throws InputError
  void validate() const;                                       // throws InputError
};

struct HierarchyEvent {
  std::string stage;  // "level 3/9 pass 1: joint", ...
  int level = 0, levelCount = 0, pass = 0;
  int texelsDone = 0, texelsTotal = 0;  // at this level
  double seconds = 0.0;                 // fitting time, including before a resume
  double E = 0.0;                       // sum of E_err over the level's texels
  double seRatioPercent = 0.0;          // of the level
  bool levelEnd = false;                // the level's final error (a trace keeps every one)
};

struct LevelStats {
  int level = 0, width = 0, height = 0, passes = 0;
  double seconds = 0.0, seRatioPercent = 0.0;
};

// Everything needed to continue a fit exactly where it stopped (checkpoints).
struct HierarchyState {
  int level = 0;           // the level being fitted
  bool upsampled = false;  // level's initial parameters are in params.back()
  int pass = 0;            // passes completed at `level`
  int band = 0;            // bands completed in the pass in progress
  double seconds = 0.0;    // fitting time spent so far
  double passStartE = 0.0;
  std::vector<std::vector<double>> params;  // levels 0 .. level
  std::vector<std::vector<double>> errors;  // E_err per texel, levels 0 .. level
  std::vector<std::uint8_t> valid;          // optimised at `level` (N'_i)
  std::vector<LevelStats> stats;            // finished levels
  // L-BFGS-B abnormal terminations (e.g. a line search that found no decrease),
  // each recovered at the solver's best point; counted for the fit report.
  int abnormal = 0;
  bool done = false;
  // Incremental J (section 7.1, "increase J if the error is large"): an
  // earlier fit with seedLobes lobes, one parameter vector per level. Each
  // level then starts from its own earlier fit with lobes added greedily on
  // the residual, instead of from the initial guess or the upsampling.
  std::vector<std::vector<double>> seed;
  int seedLobes = 0;
};

class HierarchicalFitter {
 public:
  struct Control {
    std::function<void(const HierarchyEvent&)> progress;  // several times a second
    std::function<bool()> cancelled;                      // stop (time limit, target, user)
    std::function<bool()> paused;                         // wait while true
    // Called with a consistent state after every pass and at band ends once
    // `checkpointSeconds` have passed since the last call.
    std::function<void(const HierarchyState&)> checkpoint;
    double checkpointSeconds = 60.0;
  };

  // The pyramid's levels must outlive the fitter; inputMax = max |value| of
  // the finest level (b_max of section 7.2).
  HierarchicalFitter(const Pyramid& pyramid, FitSettings fit, HierarchySettings hierarchy,
                     GradientBackend& backend, double inputMax);

  // Runs from `state` (default: the start) to the end or until cancelled;
  // returns the state reached (done = true when finished).
  HierarchyState run(const Control& control, HierarchyState state = {});

  // Levels fitted: 1 with --no-hierarchy (the finest only), else the pyramid's.
  int levelCount() const;
  const TexelStore& store(int level) const;

 private:
  // Each returns false when cancelled before finishing (s is left consistent).
  bool fitCoarsest(HierarchyState& s, const Control& c);
  void fitBruteForce(HierarchyState& s, const Control& c);
  bool upsample(HierarchyState& s, const Control& c);
  // Makes params (with their E_err) the starting point of s.level's passes.
  void startLevel(HierarchyState& s, std::vector<double> params, std::vector<double> errors);
  // The seed's parameters of s.level with lobes appended up to the fit's J.
  std::vector<double> grownSeed(const HierarchyState& s);
  bool pass(HierarchyState& s, const Control& c);
  // Refits the worst rescueFraction of `texels` from their own initial guess;
  // errors (per band texel) and local are updated where that is better.
  bool rescue(TexelFitter& fitter, const std::vector<int>& texels, std::vector<double>& local,
              std::vector<double>& errors, const std::function<void(const std::string&)>& progress,
              const Control& c);
  bool stopRequested(const Control& c);
  // sum_k w_k ||rho_t(k)||^2 over the level (the SE ratio's denominator).
  double levelNorm2(int level);
  double now() const;

  const Pyramid& pyramid_;
  FitSettings fit_;
  HierarchySettings h_;
  GradientBackend& backend_;
  double inputMax_;
  double startSeconds_ = 0.0;  // state.seconds at the start of run()
  std::chrono::steady_clock::time_point clockStart_;
  double lastCheckpoint_ = 0.0;
  std::vector<double> norm2_;  // levelNorm2 per level, -1 until computed
};

// E_err of `params` against every texel of `store`, band by band through the
// backend (the reference is the stored data; the weights are the sampling's).
metrics::ErrorSums levelErrorSums(const TexelStore& store, const FitSettings& settings,
                                  const std::vector<double>& params, GradientBackend& backend,
                                  double inputMax, std::size_t bandTexels = 8192,
                                  std::vector<double>* perTexel = nullptr);

}  // namespace lobe
