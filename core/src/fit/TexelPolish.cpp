// TexelFitter's Levenberg-Marquardt end game (docs/FITTING.md, stage 5): the
// texels in lockstep, E, g and trial points from the backend or the double
// reference, the Gauss-Newton matrix from the backend's SIMD kernel where it has
// one (CpuGradientBackend, CpuGaussNewtonKernel.h) and from GaussNewtonSystem
// otherwise, and the prior's gradient and Hessian diagonal when it is part of the
// objective.

#include "TexelFitterRun.h"
#include "lobe/fit/GaussNewtonSystem.h"
#include "lobe/model/SrbfReference.h"

namespace lobe {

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
    std::vector<double> trial, grad, trialGrad;
    double E = 0.0, Eerr = 0.0, Et = 0.0, EtErr = 0.0, damping = 1e-3;
    bool active = true, stalled = false;
  };
  const auto forEach = [](std::vector<State*>& which, auto&& fn) {
    tbb::parallel_for(std::size_t(0), which.size(), [&](std::size_t i) { fn(*which[i]); });
  };
  // E = E_err + E_addl when a prior is set (Eq. 9): the polish then stays in the
  // basin the smoothness keeps, instead of leaving it for E_err alone.
  bool onBackendH = false;
  // evaluated: E_err and g at x are those of the accepted trial point already.
  const auto systems = [&](std::vector<State*>& which, bool evaluated) {
    if (onBackend && !evaluated) {
      std::vector<EvalItem> items(which.size());
      for (std::size_t i = 0; i < which.size(); ++i) {
        which[i]->grad.assign(L.size(), 0.0);
        items[i] = {which[i]->t, progress.x(which[i]->t), &which[i]->Eerr, which[i]->grad.data()};
      }
      backend_.evaluate(L, items, freeBlocks);
      progress.outcome().evaluations += int(items.size());
    }
    if (onBackend) {
      // J^T J in the backend's SIMD lanes where it has them (CpuGradientBackend).
      std::vector<GaussNewtonItem> matrices(which.size());
      for (std::size_t i = 0; i < which.size(); ++i) {
        which[i]->H.resize(n, n);
        matrices[i] = {which[i]->t, progress.x(which[i]->t), which[i]->H.data()};
      }
      onBackendH = backend_.gaussNewtonMatrices(L, matrices, free, hessianStride);
    }
    forEach(which, [&](State& s) {
      const double* x = progress.x(s.t);
      if (onBackend) {
        // The backend's gradient is dE/dx = 2 J^T r; the system's g is J^T r.
        s.g.resize(n);
        for (int q = 0; q < n; ++q) s.g[q] = 0.5 * s.grad[std::size_t(free[q])];
        if (!onBackendH) gaussNewtonMatrix(btf_, s.t, L, x, free, s.H, hessianStride);
      } else {
        s.Eerr = gaussNewtonSystem(btf_, s.t, L, x, free, s.H, s.g, hessianStride);
      }
      s.E = s.Eerr + addPriorSystem(prior, L, s.t, x, free, s.H, s.g);
    });
  };
  // On the backend a trial point's gradient comes in the same batch as its E: most
  // trials are accepted, and an accepted one's system then needs no evaluation of
  // its own (one backend pass per iteration instead of two; a rejected trial's
  // gradient is the waste).
  const auto trialErrors = [&](std::vector<State*>& which) {
    if (onBackend) {
      std::vector<EvalItem> items(which.size());
      for (std::size_t i = 0; i < which.size(); ++i) {
        which[i]->trialGrad.assign(L.size(), 0.0);
        items[i] = {which[i]->t, which[i]->trial.data(), &which[i]->EtErr,
                    which[i]->trialGrad.data()};
      }
      backend_.evaluate(L, items, freeBlocks);
      progress.outcome().evaluations += int(items.size());
    }
    forEach(which, [&](State& s) {
      if (!onBackend)
        s.EtErr = model::objective(L, s.trial.data(), btf_.sampling(), btf_.abrdf(s.t), nullptr);
      s.Et = s.EtErr;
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
      // A is positive definite (H is J^T J, the damped diagonal positive): Cholesky,
      // blocked, took a third of the time of the pivoted LDLT, which stays the
      // fallback where rounding leaves A indefinite.
      const Eigen::LLT<Eigen::MatrixXd> llt(A);
      const Eigen::VectorXd step =
          llt.info() == Eigen::Success ? Eigen::VectorXd(llt.solve(rhs)) : A.ldlt().solve(rhs);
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
    systems(active, false);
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
            if (onBackend) {
              s->grad.swap(s->trialGrad);
              s->Eerr = s->EtErr;
            }
            s->damping = std::max(s->damping / 3.0, 1e-9);
            s->stalled = s->E - s->Et <= 1e-12 * s->E;
            accepted.push_back(s);
          } else {
            s->damping *= 4.0;
            pending.push_back(s);
          }
        }
      }
      systems(accepted, onBackend);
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

}  // namespace lobe
