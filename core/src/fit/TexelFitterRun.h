#pragma once
// TexelFitter's lockstep driver (private to core/src/fit): one fit, refine or
// polish call's texels, their current errors, progress and cancellation, and
// the L-BFGS-B stages that TexelFitter.cpp runs on them.

#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/optim/Lbfgsb.h"
#include "lobe/util/Log.h"

namespace lobe {

using Clock = std::chrono::steady_clock;
using optim::Lbfgsb;
using optim::LbfgsbOptions;
using optim::LbfgsbState;

// One fit or refine call: the texels, their current errors and the clock.
class TexelFitter::Run {
 public:
  Run(TexelFitter& fitter, const ParameterLayout& layout, const std::vector<int>& texels,
      std::vector<double>& params, const FitObserver& observer, Clock::time_point start,
      std::string stagePrefix)
      : f_(fitter),
        L_(layout),
        texels_(texels),
        params_(params),
        observer_(observer),
        start_(start),
        prefix_(std::move(stagePrefix)) {
    for (int t : texels) totalNorm2_ += f_.norm2_[t];
    // Until a texel is evaluated it counts as the zero model (100 %), so live
    // samples taken during the initial guess never flatter the fit.
    E_ = f_.norm2_;
  }

  // Continues the errors of an earlier stage (incremental J, lobe replacement).
  void inheritErrors(const Run& earlier) { E_ = earlier.E_; }
  const std::vector<double>& errors() const { return E_; }

  // fn(i) for i in [0, count), in parallel slices small enough that progress
  // and cancellation are seen several times a second.
  // perThread: texels per thread and slice (the stage's cost per texel decides it).
  template <class F>
  void sliced(std::size_t count, const std::string& stage, F&& fn, std::size_t perThread = 4) {
    const std::size_t slice = perThread * std::size_t(tbb::this_task_arena::max_concurrency());
    for (std::size_t b = 0; b < count && !cancelled(); b += slice) {
      const std::size_t e = std::min(count, b + slice);
      tbb::parallel_for(b, e, fn);
      report(stage, int(e), int(count), false);
    }
  }

  double* x(int t) { return params_.data() + std::size_t(t) * L_.size(); }
  bool cancelled() const { return outcome_.cancelled; }
  FitOutcome& outcome() { return outcome_; }

  // Texels are normalised by their own energy so that tolerances mean the same
  // for a texel at 1e-6 and one at 1e6, and a black texel (energy 0) stays at 1.
  double scale(int t) const { return f_.norm2_[t] > 0.0 ? 1.0 / f_.norm2_[t] : 1.0; }

  void setError(int t, double e) { E_[t] = std::max(e, 0.0); }
  double error(int t) const { return E_[t]; }

  double seRatioPercent() const {
    double e = 0.0;
    for (int t : texels_) e += E_[t];
    return totalNorm2_ > 0.0 ? 100.0 * e / totalNorm2_ : 0.0;
  }

  void report(const std::string& stage, int done, int total, bool force) {
    if (observer_.cancelled && observer_.cancelled()) outcome_.cancelled = true;
    const auto now = Clock::now();
    if (!observer_.progress || (!force && now - lastReport_ < std::chrono::milliseconds(250)))
      return;
    lastReport_ = now;
    FitStatus s;
    s.stage = prefix_ + stage;
    s.texelsDone = done;
    s.texelsTotal = total;
    s.seconds = std::chrono::duration<double>(now - start_).count();
    s.seRatioPercent = seRatioPercent();
    observer_.progress(s);
  }

  double seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  void evaluateErrors(const std::vector<int>& texels) {
    std::vector<EvalItem> items(texels.size());
    std::vector<double> fs(texels.size());
    for (std::size_t i = 0; i < texels.size(); ++i)
      items[i] = {texels[i], x(texels[i]), &fs[i], nullptr};
    f_.backend_.evaluate(L_, items, BlockMask{});
    for (std::size_t i = 0; i < texels.size(); ++i) setError(texels[i], fs[i]);
    outcome_.evaluations += int(texels.size());
  }

  // One block (or the joint set) by L-BFGS-B, all texels in lockstep.
  void solveRange(const std::vector<int>& texels, Range range, int maxIterations,
                  const std::string& stage) {
    const ParameterLayout& L = L_;
    struct Solver {
      std::unique_ptr<Lbfgsb> opt;
      std::vector<double> x, g;
      double f = 0.0;
      // With a prior, f is E_err + E_addl. The E_err of the solver's best point
      // (the lowest f it was given, as Lbfgsb::bestF) is what progress reports:
      // the SE ratio is of E_err alone, and reporting E_err + E_addl made the
      // trace rise at the start of every solve, by the prior's share.
      double addl = 0.0, bestTotal = std::numeric_limits<double>::infinity(),
             bestErr = std::numeric_limits<double>::infinity();
    };
    std::vector<Solver> solvers(texels.size());
    LbfgsbOptions options;
    // Objectives are scaled by the texel's energy, so f is the texel's SE ratio
    // (a fraction, usually far below 1). L-BFGS-B measures its f tolerance in units
    // of max(|f|, 1), which makes factr an absolute tolerance here: 1e7 would stop
    // at a decrease of 2e-9 per iteration, far too early for an SE of 1e-3. factr
    // = 10 (2e-15) leaves the stop to the iteration caps and pgtol.
    options.m = f_.settings_.lbfgsMemory;
    options.factr = 10.0;
    options.pgtol = 1e-12;
    options.maxIterations = maxIterations;
    options.maxEvaluations = 3 * maxIterations + 10;
    std::vector<double> lower(range.size), upper(range.size);  // the same for every texel
    f_.bounds(L_, range.offset, range.size, lower.data(), upper.data());
    tbb::parallel_for(std::size_t(0), texels.size(), [&](std::size_t i) {
      const int t = texels[i];
      Solver& s = solvers[i];
      s.x.assign(x(t), x(t) + L.size());
      s.g.assign(L.size(), 0.0);
      s.opt = std::make_unique<Lbfgsb>(range.size, options);
      s.opt->setBounds(lower.data(), upper.data());
      s.opt->start(s.x.data() + range.offset);
    });

    std::vector<std::size_t> pending(texels.size());
    for (std::size_t i = 0; i < texels.size(); ++i) pending[i] = i;
    std::vector<EvalItem> items;
    while (!pending.empty() && !outcome_.cancelled) {
      items.resize(pending.size());
      for (std::size_t p = 0; p < pending.size(); ++p) {
        Solver& s = solvers[pending[p]];
        std::copy(s.opt->x(), s.opt->x() + range.size, s.x.begin() + range.offset);
        items[p] = {texels[pending[p]], s.x.data(), &s.f, s.g.data()};
      }
      if (range.projectMu) projectMu(items);
      f_.backend_.evaluate(L_, items, range.mask);
      outcome_.evaluations += int(items.size());
      if (f_.prior_)
        tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t p) {
          const EvalItem& it = items[p];
          solvers[pending[p]].addl = f_.prior_->evaluate(L_, it.texel, it.x, it.g, range.mask);
          *it.f += solvers[pending[p]].addl;
        });
      std::vector<char> finished(pending.size(), 0);
      tbb::parallel_for(std::size_t(0), pending.size(), [&](std::size_t p) {
        Solver& s = solvers[pending[p]];
        const double sc = scale(texels[pending[p]]);
        if (s.f < s.bestTotal) {
          s.bestTotal = s.f;
          s.bestErr = s.f - s.addl;
        }
        for (int i = 0; i < range.size; ++i) s.g[range.offset + i] *= sc;
        const LbfgsbState state = s.opt->answer(s.f * sc, s.g.data() + range.offset);
        finished[p] = state != LbfgsbState::Evaluate;
      });
      std::vector<std::size_t> next;
      for (std::size_t p = 0; p < pending.size(); ++p) {
        if (!finished[p]) {
          next.push_back(pending[p]);
          continue;
        }
        commit(texels[pending[p]], solvers[pending[p]], range);
      }
      pending.swap(next);
      // Live error: texels still running count at their best point so far.
      for (std::size_t i : pending) setError(texels[i], liveError(texels[i], solvers[i]));
      report(stage, int(texels.size() - pending.size()), int(texels.size()), false);
    }
    for (std::size_t i : pending) commit(texels[i], solvers[i], range);  // cancelled
    if (range.projectMu) solveMuExactly(texels);  // mu for the committed point
  }

  // Variable projection: mu is set to its bounded least-squares optimum at each
  // point, so the solver sees min_mu E. By the envelope theorem the partial
  // gradient at that mu is the gradient of the reduced objective (exact while no
  // mu bound is active), and the solver no longer fights the strong coupling of
  // mu with the nonlinear blocks (section 6.2 notes how coupled they are).
  void projectMu(const std::vector<EvalItem>& items) {
    const int J = L_.J;
    std::vector<double> A(items.size() * J * J), B(items.size() * J * 3);
    std::vector<MuSystemItem> systems(items.size());
    for (std::size_t i = 0; i < items.size(); ++i)
      systems[i] = {items[i].texel, items[i].x, A.data() + i * J * J, B.data() + i * J * 3};
    f_.backend_.muSystems(L_, systems);
    outcome_.evaluations += int(items.size());
    tbb::parallel_for(std::size_t(0), items.size(), [&](std::size_t i) {
      if (f_.prior_)
        f_.prior_->addMuSystem(L_, items[i].texel, A.data() + i * J * J, B.data() + i * J * 3);
      const Eigen::MatrixXd mu = f_.boundedLeastSquares(rowMajor(A.data() + i * J * J, J, J),
                                                        rowMajor(B.data() + i * J * 3, J, 3));
      double* x = const_cast<double*>(items[i].x);
      for (int j = 0; j < J; ++j)
        for (int c = 0; c < 3; ++c) x[L_.mu(j, c)] = mu(j, c);
    });
  }

  static Eigen::MatrixXd rowMajor(const double* p, int rows, int cols) {
    return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        p, rows, cols);
  }

  // A solver's best point's E_err (E alone without a prior).
  template <class Solver>
  double liveError(int t, const Solver& s) const {
    return f_.prior_ ? s.bestErr : s.opt->bestF() / scale(t);
  }

  // The solver's best point replaces the block if it is no worse than the start
  // (L-BFGS-B evaluates the start first, so bestF never exceeds it); its error
  // is E_err (liveError).
  template <class Solver>
  void commit(int t, const Solver& s, Range range) {
    const Lbfgsb* opt = s.opt.get();
    if (opt->state() == LbfgsbState::Abnormal || opt->state() == LbfgsbState::Failed) {
      ++outcome_.abnormal;
      log::debug("texel " + std::to_string(t) + ": L-BFGS-B stopped with '" + opt->message() +
                 "'; kept its best point");
    }
    if (!std::isfinite(opt->bestF())) return;
    std::copy(opt->bestX(), opt->bestX() + range.size, x(t) + range.offset);
    setError(t, liveError(t, s));
  }

  // mu given the other blocks: bounded linear least squares (section 6.2).
  void solveMuExactly(const std::vector<int>& texels) {
    const ParameterLayout& L = L_;
    const int J = L.J;
    std::vector<double> A(texels.size() * J * J), B(texels.size() * J * 3);
    std::vector<MuSystemItem> items(texels.size());
    for (std::size_t i = 0; i < texels.size(); ++i)
      items[i] = {texels[i], x(texels[i]), A.data() + i * J * J, B.data() + i * J * 3};
    f_.backend_.muSystems(L_, items);
    outcome_.evaluations += int(texels.size());
    tbb::parallel_for(std::size_t(0), texels.size(), [&](std::size_t i) {
      const int t = texels[i];
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> Am(
          A.data() + i * J * J, J, J);
      Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> Bm(
          B.data() + i * J * 3, J, 3);
      Eigen::MatrixXd mu;
      if (f_.prior_) {
        // mu minimises E_err + E_addl; the error recorded stays E_err (Am, Bm).
        Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Ar = Am;
        Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Br = Bm;
        f_.prior_->addMuSystem(L, t, Ar.data(), Br.data());
        mu = f_.boundedLeastSquares(Ar, Br);
      } else {
        mu = f_.boundedLeastSquares(Am, Bm);
      }
      double e = f_.norm2_[t];
      for (int c = 0; c < 3; ++c)
        e += mu.col(c).dot(Am * mu.col(c)) - 2.0 * mu.col(c).dot(Bm.col(c));
      for (int j = 0; j < J; ++j)
        for (int c = 0; c < 3; ++c) x(t)[L.mu(j, c)] = mu(j, c);
      setError(t, e);
    });
  }

  void solveMu(const std::vector<int>& texels, const std::string& stage) {
    if (f_.settings_.muSolve == MuSolve::Exact) {
      solveMuExactly(texels);
      report(stage, int(texels.size()), int(texels.size()), false);
    } else {
      const ParameterLayout& L = L_;
      solveRange(texels, {L.muOffset(), L.blockSize(Block::Mu), BlockMask::of(Block::Mu)},
                 f_.settings_.blockIterations, stage);
    }
  }

  void normaliseCentres(const std::vector<int>& texels) {
    const ParameterLayout& L = L_;
    for (int t : texels)
      for (int j = 0; j < L.J; ++j)
        for (int n = 0; n < L.Np; ++n) {
          double* xi = x(t) + L.xi(j, n);
          const double norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
          if (norm > 1e-12)
            for (int a = 0; a < 3; ++a) xi[a] /= norm;
          else
            xi[0] = 0.0, xi[1] = 0.0, xi[2] = 1.0;
        }
  }

  // Section 6.2 "Optimize": alternate the blocks until E stops falling, then joint.
  void optimize(int maxRounds, int jointIterations) {
    const ParameterLayout& L = L_;
    const FitSettings& s = f_.settings_;
    const bool optimizedAlpha = s.parameterization == Parameterization::Optimized;
    std::vector<int> active = texels_;
    solveMu(active, "round 0: mu");
    for (int round = 1; round <= maxRounds && !active.empty() && !cancelled(); ++round) {
      std::vector<double> before(active.size());
      for (std::size_t i = 0; i < active.size(); ++i) before[i] = error(active[i]);
      const std::string r = "round " + std::to_string(round) + ": ";
      solveRange(active, {L.xiOffset(), L.blockSize(Block::Xi), BlockMask::of(Block::Xi)},
                 s.blockIterations, r + "xi");
      normaliseCentres(active);
      solveMu(active, r + "mu");
      solveRange(active,
                 {L.lambdaOffset(), L.blockSize(Block::Lambda), BlockMask::of(Block::Lambda)},
                 s.blockIterations, r + "lambda");
      solveMu(active, r + "mu");
      if (optimizedAlpha) {
        solveRange(active,
                   {L.alphaOffset(), L.blockSize(Block::Alpha), BlockMask::of(Block::Alpha)},
                   s.blockIterations, r + "alpha");
        solveMu(active, r + "mu");
      }
      std::vector<int> still;
      for (std::size_t i = 0; i < active.size(); ++i)
        if (before[i] - error(active[i]) > s.roundTolerance * before[i]) still.push_back(active[i]);
      active.swap(still);
    }
    if (jointIterations > 0 && !cancelled()) {
      const bool project = s.muSolve == MuSolve::Exact;
      const int begin = project ? L.xiOffset() : 0;
      const int end = optimizedAlpha ? L.size() : L.alphaOffset();
      BlockMask mask = BlockMask::of(Block::Xi) | BlockMask::of(Block::Lambda);
      if (!project) mask = mask | BlockMask::of(Block::Mu);
      if (optimizedAlpha) mask = mask | BlockMask::of(Block::Alpha);
      solveRange(texels_, {begin, end - begin, mask, project}, jointIterations, "joint");
      normaliseCentres(texels_);
    }
  }

 private:
  TexelFitter& f_;
  ParameterLayout L_;
  const std::vector<int>& texels_;
  std::vector<double>& params_;
  const FitObserver& observer_;
  Clock::time_point start_;
  std::string prefix_;
  Clock::time_point lastReport_{};
  double totalNorm2_ = 0.0;
  std::vector<double> E_;
  FitOutcome outcome_;
};

}  // namespace lobe
