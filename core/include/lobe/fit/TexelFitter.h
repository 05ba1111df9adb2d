#pragma once
// Per-texel fitting (section 6.2, "Optimize"), many texels in lockstep.
//
// Each texel is a small bounded problem. Its L-BFGS-B solver is a reverse-
// communication state machine, so a batch of solvers hands all pending points
// to the GradientBackend in one call (README.md, "Layout"). A fit alternates the blocks
// mu (exact bounded least squares by default), xi, lambda and alpha, round by
// round until E stops falling, then refines all blocks jointly.

#include <Eigen/Core>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "lobe/fit/FitSettings.h"
#include "lobe/fit/GradientBackend.h"
#include "lobe/fit/TexelPrior.h"

namespace lobe {

class Btf;

struct FitStatus {
  std::string stage;   // "initial guess", "round 2: xi", "joint", ...
  int texelsDone = 0;  // texels whose stage has finished
  int texelsTotal = 0;
  double seconds = 0.0;         // since the fit started
  double seRatioPercent = 0.0;  // over the texels being fitted, at their current best
};

struct FitObserver {
  std::function<void(const FitStatus&)> progress;  // throttled to about 4 calls a second
  std::function<bool()> cancelled;                 // polled between lockstep steps
};

struct FitOutcome {
  bool cancelled = false;
  double seconds = 0.0;
  int evaluations = 0;  // backend evaluations (texel x point)
  int abnormal = 0;     // L-BFGS-B abnormal terminations, recovered from their best point
};

class TexelFitter {
 public:
  // Binds the backend to btf. Throws InputError for invalid settings.
  TexelFitter(GradientBackend& backend, const Btf& btf, FitSettings settings);

  const FitSettings& settings() const { return settings_; }
  const ParameterLayout& layout() const { return layout_; }
  double bMax() const { return bMax_; }
  // Section 7.2 bounds for parameters [offset, offset + size).
  void bounds(const ParameterLayout& L, int offset, int size, double* lower, double* upper) const;

  // sum_k w_k ||rho_t(k)||^2 per texel: E_err of the zero model.
  const std::vector<double>& norm2() const { return norm2_; }

  // Fits `texels` from the section 6.1 initial guess (with restarts if Np > 3).
  // params holds texelCount() x layout().size() numbers, one row per texel.
  FitOutcome fit(const std::vector<int>& texels, std::vector<double>& params,
                 const FitObserver& observer = {});

  // Optimises `texels` from the parameters already in `params`.
  FitOutcome refine(const std::vector<int>& texels, std::vector<double>& params,
                    const FitObserver& observer = {});

  // The same with explicit effort: `rounds` of block alternation, then
  // `jointIterations` of the joint solve, then `lmIterations` of the polish
  // (which sees E_err only). The hierarchy's finer levels start close to the
  // optimum and need far less than a fit from the initial guess.
  struct Effort {
    int rounds = 0, jointIterations = 40, lmIterations = 0;
    // The polish's Gauss-Newton matrix from every s-th pair (gaussNewtonSystem).
    int lmHessianStride = 1;
    // The polish minimises E_err + E_addl (Eq. 9) when a prior is set, instead
    // of E_err alone.
    bool lmWithPrior = false;
    // The polish's E, gradient and trial points from the backend's kernel (the
    // float CPU kernel by default) and only its Gauss-Newton matrix in double over
    // the subsampled pairs; false: everything from the double reference over all
    // pairs, far slower, for tests that compare the two.
    bool lmOnBackend = true;
  };
  FitOutcome refine(const std::vector<int>& texels, std::vector<double>& params, Effort effort,
                    const FitObserver& observer = {});

  // For each texels[i], tries candidates[i] (full parameter vectors, e.g. the
  // parameters of neighbours or parents) against the texel's current
  // parameters: each with mu solved exactly for this texel's data, and keeps
  // the lowest E_err. Returns how many texels took a candidate.
  int chooseStart(const std::vector<int>& texels, std::vector<double>& params,
                  const std::vector<std::vector<const double*>>& candidates);

  // E = E_err + E_addl (Eq. 9): the prior is added to every solve from now on
  // (nullptr removes it). Errors reported by the fitter remain E_err alone.
  void setPrior(const TexelPrior* prior) { prior_ = prior; }

  // E_err of every texel after the last refine (indexed by texel; entries of
  // texels it did not touch are unspecified).
  const std::vector<double>& lastErrors() const { return lastErrors_; }

  // b_max of section 7.2 is the largest |input value| of the whole BTF; a fit
  // of a part of it (a band of texels) is given the whole's value.
  void setBMax(double inputMax) { bMax_ = settings_.muBoundScale * inputMax; }

  // E_err (Eq. 10) of each listed texel at params, in one backend pass.
  std::vector<double> errors(const std::vector<int>& texels, const std::vector<double>& params);

 private:
  struct Range {
    int offset, size;
    BlockMask mask;
    bool projectMu = false;  // solve mu exactly at every point (variable projection)
  };
  class Run;

  // After the fit: each lobe in turn is removed and re-placed by the greedy search
  // on the residual of the others, then all are refitted; kept where E falls.
  void replaceLobes(const std::vector<int>& texels, std::vector<double>& params,
                    std::vector<double>& E, const FitObserver& observer,
                    std::chrono::steady_clock::time_point start, FitOutcome& total);

  // Levenberg-Marquardt on all free parameters, the texels in lockstep; the
  // Gauss-Newton matrix is assembled in double on the CPU from the texel's data,
  // E and g likewise or (onBackend) by the backend.
  void polish(const std::vector<int>& texels, std::vector<double>& params,
              std::vector<double>& errors, const FitObserver& observer,
              std::chrono::steady_clock::time_point start, int iterations, int hessianStride = 1,
              bool withPrior = false, bool onBackend = true);

  // With a prior set: adds its half gradient into g and its half Hessian's
  // diagonal into H (the Gauss-Newton system's convention); returns E_addl at x.
  double addPriorSystem(const TexelPrior* prior, const ParameterLayout& L, int texel,
                        const double* x, const std::vector<int>& free, Eigen::MatrixXd& H,
                        Eigen::VectorXd& g) const;

  // argmin over |mu| <= b_max of sum_c mu_c^T A mu_c - 2 B_c . mu_c (the mu block).
  Eigen::MatrixXd boundedLeastSquares(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                      const Eigen::Ref<const Eigen::MatrixXd>& B) const;

  GradientBackend& backend_;
  const Btf& btf_;
  FitSettings settings_;
  ParameterLayout layout_;
  double bMax_ = 0.0;
  const TexelPrior* prior_ = nullptr;
  std::vector<double> lastErrors_;
  std::vector<double> norm2_;  // sum_k w_k ||rho_t(k)||^2 per texel
};

}  // namespace lobe
