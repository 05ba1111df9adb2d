#include "lobe/fit/TexelFitter.h"

#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>

#include "lobe/btf/Btf.h"
#include "lobe/fit/GaussNewtonSystem.h"
#include "lobe/fit/InitialGuess.h"
#include "lobe/model/CoefficientSolve.h"
#include "lobe/model/SrbfReference.h"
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
          *it.f += f_.prior_->evaluate(L_, it.texel, it.x, it.g, range.mask);
        });
      std::vector<char> finished(pending.size(), 0);
      tbb::parallel_for(std::size_t(0), pending.size(), [&](std::size_t p) {
        Solver& s = solvers[pending[p]];
        const double sc = scale(texels[pending[p]]);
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
        commit(texels[pending[p]], solvers[pending[p]].opt.get(), range);
      }
      pending.swap(next);
      // Live error: texels still running count at their best point so far.
      for (std::size_t i : pending) setError(texels[i], solvers[i].opt->bestF() / scale(texels[i]));
      report(stage, int(texels.size() - pending.size()), int(texels.size()), false);
    }
    for (std::size_t i : pending) commit(texels[i], solvers[i].opt.get(), range);  // cancelled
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

  // The solver's best point replaces the block if it is no worse than the start
  // (L-BFGS-B evaluates the start first, so bestF never exceeds it).
  void commit(int t, const Lbfgsb* opt, Range range) {
    if (opt->state() == LbfgsbState::Abnormal || opt->state() == LbfgsbState::Failed) {
      ++outcome_.abnormal;
      log::debug("texel " + std::to_string(t) + ": L-BFGS-B stopped with '" + opt->message() +
                 "'; kept its best point");
    }
    if (!std::isfinite(opt->bestF())) return;
    std::copy(opt->bestX(), opt->bestX() + range.size, x(t) + range.offset);
    setError(t, opt->bestF() / scale(t));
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

TexelFitter::TexelFitter(GradientBackend& backend, const Btf& btf, FitSettings settings)
    : backend_(backend), btf_(btf), settings_(settings), layout_(settings.layout()) {
  settings_.validate();
  backend_.bind(btf_);
  norm2_.assign(btf.texelCount(), 0.0);
  const int K = btf.pairCount();
  const Sampling& S = btf.sampling();
  std::vector<double> texelMax(btf.texelCount(), 0.0);
  tbb::parallel_for(0, btf.texelCount(), [&](int t) {
    const float* rho = btf.abrdf(t);
    double n2 = 0.0, m = 0.0;
    for (int k = 0; k < K; ++k)
      for (int c = 0; c < 3; ++c) {
        const double v = rho[3 * k + c];
        n2 += S.weight(k) * v * v;
        m = std::max(m, std::abs(v));
      }
    norm2_[t] = n2;
    texelMax[t] = m;
  });
  bMax_ = settings_.muBoundScale * *std::max_element(texelMax.begin(), texelMax.end());
}

void TexelFitter::bounds(const ParameterLayout& L, int offset, int size, double* lower,
                         double* upper) const {
  for (int i = 0; i < size; ++i) {
    const int p = offset + i;
    if (p < L.xiOffset()) {  // mu: [-b_max, b_max], section 7.2
      lower[i] = -bMax_;
      upper[i] = bMax_;
    } else if (p < L.lambdaOffset()) {  // centres: normalised inside the model
      lower[i] = -2.0;
      upper[i] = 2.0;
    } else if (p < L.alphaOffset()) {
      lower[i] = settings_.lambdaMin;
      upper[i] = settings_.lambdaMax;
    } else {
      lower[i] = -settings_.alphaBound;
      upper[i] = settings_.alphaBound;
    }
  }
}

Eigen::MatrixXd TexelFitter::boundedLeastSquares(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                                 const Eigen::Ref<const Eigen::MatrixXd>& B) const {
  // A ridge of 1e-12 of the mean diagonal keeps coincident or vanishing lobes solvable
  // without moving a well-posed solution measurably.
  return model::solveCoefficients(A, B, 1e-12, bMax_);
}

FitOutcome TexelFitter::fit(const std::vector<int>& texels, std::vector<double>& params,
                            const FitObserver& observer) {
  const int n = layout_.size();
  const int Np = layout_.Np;
  params.resize(std::size_t(btf_.texelCount()) * n);
  const int restarts = Np > 3 ? std::max(1, settings_.restarts) : 1;
  std::vector<double> bestE(btf_.texelCount(), std::numeric_limits<double>::infinity());
  FitOutcome total;
  const auto start = Clock::now();
  auto accumulate = [&](Run& run) {
    total.cancelled = total.cancelled || run.outcome().cancelled;
    total.evaluations += run.outcome().evaluations;
    total.abnormal += run.outcome().abnormal;
  };
  for (int r = 0; r < restarts && !total.cancelled; ++r) {
    const std::vector<double> alphas = initialAlphas(Np, settings_.seed, r);
    const std::string restart = restarts > 1 ? "restart " + std::to_string(r + 1) + ": " : "";
    std::vector<double> trial(params.size());
    std::unique_ptr<Run> last;
    if (settings_.growth == LobeGrowth::AllAtOnce) {
      last = std::make_unique<Run>(*this, layout_, texels, trial, observer, start, restart);
      last->report("initial guess", 0, int(texels.size()), true);
      last->sliced(texels.size(), "initial guess", [&](std::size_t i) {
        initialGuess(btf_, texels[i], settings_, alphas, bMax_, last->x(texels[i]));
      });
      last->evaluateErrors(texels);
      last->report("initial guess", int(texels.size()), int(texels.size()), true);
      last->optimize(settings_.maxRounds, settings_.jointIterations);
    } else {
      // Incremental J: J = 1, 2, ... each from the optimised fit of the previous J.
      // Intermediate sizes get fewer rounds: only the final J is reported.
      ParameterLayout from{0, Np};
      std::vector<double> current(std::size_t(btf_.texelCount()) * from.size());
      for (int t : texels)
        std::copy(alphas.begin(), alphas.end(), current.begin() + t * from.size());
      std::unique_ptr<Run> previous;
      for (int j = 1; j <= layout_.J && !total.cancelled; ++j) {
        const ParameterLayout to{j, Np};
        const bool final = j == layout_.J;
        std::vector<double> intermediate;
        std::vector<double>& next = final ? trial : intermediate;
        next.assign(std::size_t(btf_.texelCount()) * to.size(), 0.0);
        auto run = std::make_unique<Run>(*this, to, texels, next, observer, start,
                                         restart + "J=" + std::to_string(j) + ": ");
        if (previous) run->inheritErrors(*previous);
        run->report("add lobe", 0, int(texels.size()), true);
        run->sliced(texels.size(), "add lobe", [&](std::size_t i) {
          const int t = texels[i];
          appendGreedyLobe(btf_, t, from, current.data() + std::size_t(t) * from.size(), settings_,
                           bMax_, next.data() + std::size_t(t) * to.size());
        });
        run->evaluateErrors(texels);
        run->optimize(final ? settings_.maxRounds : std::min(settings_.maxRounds, 3),
                      final ? settings_.jointIterations : settings_.jointIterations / 3);
        if (!final) {
          accumulate(*run);
          current.swap(next);
          from = to;
          previous = std::move(run);
        } else {
          last = std::move(run);
        }
      }
    }
    if (!last) break;
    accumulate(*last);
    // Every restart is finished (replacement, polish) before the best is kept,
    // so restarts compare final results.
    std::vector<double> trialE = last->errors();
    replaceLobes(texels, trial, trialE, observer, start, total);
    if (settings_.lmIterations > 0 && !total.cancelled)
      polish(texels, trial, trialE, observer, start, settings_.lmIterations, 1, false, true);
    last->report("done", int(texels.size()), int(texels.size()), true);
    for (int t : texels) {
      if (trialE[t] < bestE[t]) {
        bestE[t] = trialE[t];
        std::copy(trial.begin() + std::size_t(t) * n, trial.begin() + std::size_t(t + 1) * n,
                  params.begin() + std::size_t(t) * n);
      }
    }
  }
  total.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return total;
}

void TexelFitter::polish(const std::vector<int>& texels, std::vector<double>& params,
                         std::vector<double>& errors, const FitObserver& observer,
                         Clock::time_point start, int iterations, int hessianStride, bool withPrior,
                         bool onBackend) {
  const ParameterLayout& L = layout_;
  const TexelPrior* prior = withPrior ? prior_ : nullptr;
  const bool optimizedAlpha = settings_.parameterization == Parameterization::Optimized;
  std::vector<int> free;
  for (int i = 0; i < (optimizedAlpha ? L.size() : L.alphaOffset()); ++i) free.push_back(i);
  const int n = int(free.size());
  const BlockMask freeBlocks =
      optimizedAlpha
          ? BlockMask::all()
          : BlockMask::of(Block::Mu) | BlockMask::of(Block::Xi) | BlockMask::of(Block::Lambda);
  std::vector<double> lo(n), hi(n);
  bounds(L, 0, n, lo.data(), hi.data());
  std::vector<Block> blockOf(n);
  for (int q = 0; q < n; ++q)
    blockOf[q] = free[q] < L.xiOffset()       ? Block::Mu
                 : free[q] < L.lambdaOffset() ? Block::Xi
                 : free[q] < L.alphaOffset()  ? Block::Lambda
                                              : Block::Alpha;
  Run progress(*this, L, texels, params, observer, start, "");
  for (int t : texels) progress.setError(t, errors[t]);

  // The texels advance in lockstep, so that E, g and the trial points of a step
  // are one backend batch each (onBackend); otherwise each texel's E, g and trial
  // objectives are the double reference, formed in parallel. A texel's sequence of
  // steps, dampings and acceptances is the same either way as a one-texel loop.
  struct State {
    int t = 0;
    Eigen::MatrixXd H;
    Eigen::VectorXd g, diag;
    std::vector<char> held;
    std::vector<double> trial, grad;
    double E = 0.0, Eerr = 0.0, Et = 0.0, damping = 1e-3;
    bool active = true, stalled = false;
  };
  const auto forEach = [](std::vector<State*>& which, auto&& fn) {
    tbb::parallel_for(std::size_t(0), which.size(), [&](std::size_t i) { fn(*which[i]); });
  };
  // E = E_err + E_addl when a prior is set (Eq. 9): the polish then stays in the
  // basin the smoothness keeps, instead of leaving it for E_err alone.
  const auto systems = [&](std::vector<State*>& which) {
    if (onBackend) {
      std::vector<EvalItem> items(which.size());
      for (std::size_t i = 0; i < which.size(); ++i) {
        which[i]->grad.assign(L.size(), 0.0);
        items[i] = {which[i]->t, progress.x(which[i]->t), &which[i]->Eerr, which[i]->grad.data()};
      }
      backend_.evaluate(L, items, freeBlocks);
      progress.outcome().evaluations += int(items.size());
    }
    forEach(which, [&](State& s) {
      const double* x = progress.x(s.t);
      if (onBackend) {
        // The backend's gradient is dE/dx = 2 J^T r; the system's g is J^T r.
        s.g.resize(n);
        for (int q = 0; q < n; ++q) s.g[q] = 0.5 * s.grad[std::size_t(free[q])];
        gaussNewtonMatrix(btf_, s.t, L, x, free, s.H, hessianStride);
      } else {
        s.Eerr = gaussNewtonSystem(btf_, s.t, L, x, free, s.H, s.g, hessianStride);
      }
      s.E = s.Eerr + addPriorSystem(prior, L, s.t, x, free, s.H, s.g);
    });
  };
  const auto trialErrors = [&](std::vector<State*>& which) {
    if (onBackend) {
      std::vector<EvalItem> items(which.size());
      for (std::size_t i = 0; i < which.size(); ++i)
        items[i] = {which[i]->t, which[i]->trial.data(), &which[i]->Et, nullptr};
      backend_.evaluate(L, items, BlockMask{});
      progress.outcome().evaluations += int(items.size());
    }
    forEach(which, [&](State& s) {
      if (!onBackend)
        s.Et = model::objective(L, s.trial.data(), btf_.sampling(), btf_.abrdf(s.t), nullptr);
      if (prior) s.Et += prior->evaluate(L, s.t, s.trial.data(), nullptr, BlockMask::all());
    });
  };
  // Levenberg-Marquardt with Marquardt's diagonal scaling; the floor of 1e-12 of the
  // largest diagonal keeps gauge directions (the radial part of each centre, the
  // common scale of an alpha pair) solvable. The floor is taken per block: the mu
  // entries of H do not change when the data is scaled by s, those of xi, lambda
  // and alpha scale by s^2, so one floor over all of them made the polish depend on
  // the data's scale (at 1e-6 or 1e6 it floored a whole block; tests/numerics
  // ExtremeCases.DynamicRange...). Per block, Marquardt's scaling keeps the step
  // invariant to the scale. Variables on a bound whose descent direction points
  // outwards are held (an active set; clamping their steps instead stalls the
  // iteration).
  const auto prepare = [&](State& s) {
    const double* x = progress.x(s.t);
    s.diag = s.H.diagonal();
    for (const Block b : {Block::Mu, Block::Xi, Block::Lambda, Block::Alpha}) {
      double largest = 0.0;
      for (int q = 0; q < n; ++q)
        if (blockOf[q] == b) largest = std::max(largest, s.diag[q]);
      for (int q = 0; q < n; ++q)
        if (blockOf[q] == b) s.diag[q] = std::max(s.diag[q], 1e-12 * std::max(largest, 1e-300));
    }
    s.held.assign(std::size_t(n), 0);
    for (int q = 0; q < n; ++q) {
      const double v = x[free[q]];
      s.held[q] = (v <= lo[q] && s.g[q] > 0.0) || (v >= hi[q] && s.g[q] < 0.0);
    }
  };
  // The next trial point at the current damping; false once the damping is spent.
  // Steps are projected into the section 7.2 bounds.
  const auto propose = [&](State& s) {
    const double* x = progress.x(s.t);
    while (s.damping < 1e12) {
      Eigen::MatrixXd A = s.H;
      A.diagonal() += s.damping * s.diag;
      Eigen::VectorXd rhs = -s.g;
      for (int q = 0; q < n; ++q)
        if (s.held[q]) {
          A.row(q).setZero();
          A.col(q).setZero();
          A(q, q) = 1.0;
          rhs[q] = 0.0;
        }
      const Eigen::VectorXd step = A.ldlt().solve(rhs);
      if (!step.allFinite()) {
        s.damping *= 4.0;
        continue;
      }
      s.trial.assign(x, x + L.size());
      for (int q = 0; q < n; ++q) s.trial[free[q]] = std::clamp(x[free[q]] + step[q], lo[q], hi[q]);
      return true;
    }
    return false;
  };

  // Batches bound the memory of the Gauss-Newton matrices (n^2 doubles per texel).
  constexpr std::size_t kBatch = 256;
  std::vector<State> states;
  for (std::size_t b = 0; b < texels.size() && !progress.cancelled(); b += kBatch) {
    const std::size_t e = std::min(texels.size(), b + kBatch);
    states.assign(e - b, State{});
    std::vector<State*> active;
    for (std::size_t i = b; i < e; ++i) {
      states[i - b].t = texels[i];
      active.push_back(&states[i - b]);
    }
    systems(active);
    for (int it = 0; it < iterations && !active.empty() && !progress.cancelled(); ++it) {
      forEach(active, prepare);
      std::vector<State*> pending = active, accepted;
      while (!pending.empty()) {
        std::vector<char> proposed(pending.size());
        tbb::parallel_for(std::size_t(0), pending.size(),
                          [&](std::size_t i) { proposed[i] = propose(*pending[i]); });
        std::vector<State*> trying;
        for (std::size_t i = 0; i < pending.size(); ++i)
          if (proposed[i])
            trying.push_back(pending[i]);
          else
            pending[i]->active = false;  // no step lowers E at any damping
        trialErrors(trying);
        pending.clear();
        for (State* s : trying) {
          if (s->Et < s->E) {
            std::copy(s->trial.begin(), s->trial.end(), progress.x(s->t));
            s->damping = std::max(s->damping / 3.0, 1e-9);
            s->stalled = s->E - s->Et <= 1e-12 * s->E;
            accepted.push_back(s);
          } else {
            s->damping *= 4.0;
            pending.push_back(s);
          }
        }
      }
      systems(accepted);
      std::vector<State*> next;
      for (State* s : accepted) {
        progress.setError(s->t, s->Eerr);
        if (!s->stalled) next.push_back(s);
      }
      active.swap(next);
      progress.report("polish", int(b), int(texels.size()), false);
    }
    for (State& s : states) {
      double* x = progress.x(s.t);
      for (int j = 0; j < L.J; ++j)
        for (int v = 0; v < L.Np; ++v) {
          double* xi = x + L.xi(j, v);
          const double norm = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
          if (norm > 1e-12)
            for (int a = 0; a < 3; ++a) xi[a] /= norm;
        }
      errors[s.t] = s.Eerr;
    }
  }
  progress.report("polish", int(texels.size()), int(texels.size()), true);
}

double TexelFitter::addPriorSystem(const TexelPrior* prior, const ParameterLayout& L, int t,
                                   const double* x, const std::vector<int>& free,
                                   Eigen::MatrixXd& H, Eigen::VectorXd& g) const {
  if (!prior) return 0.0;
  // H and g of gaussNewtonSystem are J^T J and J^T r, half the Hessian and the
  // gradient of E_err; the prior's enter at the same half. Its Hessian is taken
  // on the diagonal only and floored at 0: the quadratic terms (Eq. 16, 18, 20)
  // are diagonal there, and the damping of the polish absorbs what the centre
  // terms (Eq. 17, 19) leave out.
  std::vector<double> grad(L.size(), 0.0), hdiag(L.size(), 0.0);
  const double E = prior->evaluate(L, t, x, grad.data(), BlockMask::all());
  prior->addHessianDiagonal(L, t, x, hdiag.data());
  for (int q = 0; q < int(free.size()); ++q) {
    const int i = free[q];
    g[q] += 0.5 * grad[i];
    H(q, q) += 0.5 * std::max(0.0, hdiag[i]);
  }
  return E;
}

void TexelFitter::replaceLobes(const std::vector<int>& texels, std::vector<double>& params,
                               std::vector<double>& E, const FitObserver& observer,
                               Clock::time_point start, FitOutcome& total) {
  const ParameterLayout& L = layout_;
  if (L.J < 2) return;
  const ParameterLayout fewer{L.J - 1, L.Np};
  const std::size_t n = L.size();
  for (int pass = 0; pass < settings_.replacementPasses && !total.cancelled; ++pass) {
    for (int j = 0; j < L.J && !total.cancelled; ++j) {
      // Drop lobe j, then let the greedy search place a lobe where the residual
      // of the remaining J - 1 is largest; keep the result only where it is better.
      std::vector<double> trial(params.size());
      Run run(*this, L, texels, trial, observer, start,
              "replace lobe " + std::to_string(j + 1) + ": ");
      for (int t : texels) run.setError(t, E[t]);
      run.sliced(texels.size(), "re-place", [&](std::size_t i) {
        const int t = texels[i];
        const double* x = params.data() + t * n;
        std::vector<double> without(fewer.size());
        for (int k = 0, kk = 0; k < L.J; ++k) {
          if (k == j) continue;
          for (int c = 0; c < 3; ++c) without[fewer.mu(kk, c)] = x[L.mu(k, c)];
          for (int v = 0; v < L.Np; ++v) {
            for (int a = 0; a < 3; ++a) without[fewer.xi(kk, v) + a] = x[L.xi(k, v) + a];
            without[fewer.lambda(kk, v)] = x[L.lambda(k, v)];
          }
          ++kk;
        }
        std::copy(x + L.alphaOffset(), x + L.size(), without.begin() + fewer.alphaOffset());
        appendGreedyLobe(btf_, t, fewer, without.data(), settings_, bMax_, trial.data() + t * n);
      });
      run.evaluateErrors(texels);
      run.optimize(0, settings_.jointIterations);
      for (int t : texels)
        if (run.error(t) < E[t]) {
          E[t] = run.error(t);
          std::copy(trial.begin() + t * n, trial.begin() + (t + 1) * n, params.begin() + t * n);
        }
      total.cancelled = total.cancelled || run.outcome().cancelled;
      total.evaluations += run.outcome().evaluations;
      total.abnormal += run.outcome().abnormal;
    }
  }
}

FitOutcome TexelFitter::refine(const std::vector<int>& texels, std::vector<double>& params,
                               const FitObserver& observer) {
  return refine(texels, params, {settings_.maxRounds, settings_.jointIterations, 0}, observer);
}

FitOutcome TexelFitter::refine(const std::vector<int>& texels, std::vector<double>& params,
                               Effort effort, const FitObserver& observer) {
  const auto start = Clock::now();
  Run run(*this, layout_, texels, params, observer, start, "");
  run.evaluateErrors(texels);
  run.optimize(effort.rounds, effort.jointIterations);
  FitOutcome o = run.outcome();
  std::vector<double> E = run.errors();
  if (prior_) {
    // The solves recorded E_err + E_addl; report E_err alone.
    run.evaluateErrors(texels);
    E = run.errors();
  }
  if (effort.lmIterations > 0 && !o.cancelled)
    polish(texels, params, E, observer, start, effort.lmIterations, effort.lmHessianStride,
           effort.lmWithPrior, effort.lmOnBackend);
  o.seconds = run.seconds();
  lastErrors_ = std::move(E);
  return o;
}

int TexelFitter::chooseStart(const std::vector<int>& texels, std::vector<double>& params,
                             const std::vector<std::vector<const double*>>& candidates) {
  const ParameterLayout& L = layout_;
  const int n = L.size(), J = L.J;
  // One flat batch: the current point, then every candidate, per texel.
  std::vector<std::size_t> begin(texels.size() + 1, 0);
  for (std::size_t i = 0; i < texels.size(); ++i)
    begin[i + 1] = begin[i] + 1 + candidates[i].size();
  const std::size_t total = begin.back();
  std::vector<double> x(total * std::size_t(n)), A(total * J * J), B(total * J * 3), f(total);
  std::vector<MuSystemItem> systems(total);
  std::vector<EvalItem> items(total);
  for (std::size_t i = 0; i < texels.size(); ++i)
    for (std::size_t c = begin[i]; c < begin[i + 1]; ++c) {
      const double* src = c == begin[i] ? params.data() + std::size_t(texels[i]) * n
                                        : candidates[i][c - begin[i] - 1];
      std::copy(src, src + n, x.begin() + std::ptrdiff_t(c * n));
      systems[c] = {texels[i], x.data() + c * n, A.data() + c * J * J, B.data() + c * J * 3};
      items[c] = {texels[i], x.data() + c * n, &f[c], nullptr};
    }
  backend_.muSystems(L, systems);
  tbb::parallel_for(std::size_t(0), total, [&](std::size_t c) {
    const Eigen::MatrixXd mu = boundedLeastSquares(
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            A.data() + c * J * J, J, J),
        Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
            B.data() + c * J * 3, J, 3));
    for (int j = 0; j < J; ++j)
      for (int ch = 0; ch < 3; ++ch) x[c * n + std::size_t(L.mu(j, ch))] = mu(j, ch);
  });
  backend_.evaluate(L, items, BlockMask{});
  int taken = 0;
  for (std::size_t i = 0; i < texels.size(); ++i) {
    std::size_t best = begin[i];
    for (std::size_t c = begin[i] + 1; c < begin[i + 1]; ++c)
      if (f[c] < f[best]) best = c;
    // The current point also gets its exact mu: never worse than before.
    std::copy(x.begin() + std::ptrdiff_t(best * n), x.begin() + std::ptrdiff_t((best + 1) * n),
              params.begin() + std::ptrdiff_t(std::size_t(texels[i]) * n));
    taken += best != begin[i];
  }
  return taken;
}

std::vector<double> TexelFitter::errors(const std::vector<int>& texels,
                                        const std::vector<double>& params) {
  std::vector<double> e(texels.size());
  std::vector<EvalItem> items(texels.size());
  for (std::size_t i = 0; i < texels.size(); ++i)
    items[i] = {texels[i], params.data() + std::size_t(texels[i]) * layout_.size(), &e[i], nullptr};
  backend_.evaluate(layout_, items, BlockMask{});
  return e;
}

}  // namespace lobe
