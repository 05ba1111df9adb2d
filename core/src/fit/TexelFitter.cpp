#include "lobe/fit/TexelFitter.h"

#include "TexelFitterRun.h"
#include "lobe/fit/InitialGuess.h"
#include "lobe/model/CoefficientSolve.h"

namespace lobe {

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
    if (p < L.xiOffset()) {  // mu: [-b_max, b_max], section 7.2 ([0, b_max] editable)
      lower[i] = settings_.muLower(bMax_);
      upper[i] = bMax_;
    } else if (p < L.lambdaOffset()) {  // centres: normalised inside the model
      // Editable: the z component >= 0 keeps the centre on the upper hemisphere.
      lower[i] = settings_.editable && (p - L.xiOffset()) % 3 == 2 ? 0.0 : -2.0;
      upper[i] = 2.0;
    } else if (p < L.alphaOffset()) {
      lower[i] = settings_.lambdaLower();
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
  return model::solveCoefficients(A, B, 1e-12, settings_.muLower(bMax_), bMax_);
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
