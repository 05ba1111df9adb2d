// One pass of Optimize over a hierarchy level (section 5, Eq. 9 and 15-20):
// bands of rows, colour classes in lockstep, candidate starts, the solve, and
// the targeted end game and rescue (docs/FITTING.md, "The hierarchy").

#include <algorithm>
#include <cmath>

#include "HierarchyHelpers.h"
#include "lobe/btf/Btf.h"
#include "lobe/fit/HierarchicalFitter.h"
#include "lobe/fit/InitialGuess.h"
#include "lobe/fit/LobeCorrespondence.h"
#include "lobe/fit/Smoothness.h"

namespace lobe {

using hierarchy::bandRows;
using hierarchy::sum;

namespace {

// The large levels' joint iterations are set for J <= kFineEffortLobes and grow in
// proportion above it: a J = 16 texel has twice the unknowns of a J = 8 one, and
// with the J = 8 budget its fit stopped far from converged (docs/BENCHMARKS.md,
// "More lobes and the large levels' effort").
constexpr int kFineEffortLobes = 8;

TexelFitter::Effort fineEffortFor(TexelFitter::Effort effort, int lobes) {
  if (lobes > kFineEffortLobes)
    effort.jointIterations =
        (effort.jointIterations * lobes + kFineEffortLobes - 1) / kFineEffortLobes;
  return effort;
}

// The ceil(fraction x size) texels with the largest errors (indexed by texel),
// in increasing index order; ties by index, so the choice never depends on threads.
std::vector<int> largestErrors(const std::vector<int>& texels, const std::vector<double>& errors,
                               double fraction) {
  std::vector<int> order = texels;
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return errors[std::size_t(a)] > errors[std::size_t(b)]; });
  const std::size_t m =
      std::min(order.size(), std::size_t(std::ceil(fraction * double(order.size()))));
  std::vector<int> chosen(order.begin(), order.begin() + std::ptrdiff_t(m));
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

}  // namespace

bool HierarchicalFitter::pass(HierarchyState& s, const Control& c) {
  const int i = s.level;
  const TexelStore& st = store(i);
  const ParameterLayout L = fit_.layout();
  const int n = L.size();
  const int W = st.width(), H = st.height();
  const int r = h_.neighbourRadius, colours = (r + 1) * (r + 1);
  // Level 0 has no parent (it is only refined here when growing J).
  const bool hasParent = i > 0;
  const int parentW = hasParent ? store(i - 1).width() : 0;
  const int parentH = hasParent ? store(i - 1).height() : 0;
  std::vector<double>& params = s.params[std::size_t(i)];
  std::vector<double>& errors = s.errors[std::size_t(i)];
  const std::vector<double>& parentParams = s.params[std::size_t(hasParent ? i - 1 : i)];
  const bool full = st.texelCount() <= h_.fullEffortTexels;
  const TexelFitter::Effort effort =
      full ? TexelFitter::Effort{fit_.maxRounds, fit_.jointIterations, fit_.lmIterations}
           : fineEffortFor(h_.fineEffort, fit_.lobes);
  const int rows = bandRows(st, h_.bandTexels);
  const int bands = (H + rows - 1) / rows;
  double weightSum = 0.0;
  for (int k = 0; k < st.pairCount(); ++k) weightSum += st.sampling().weight(k);
  const std::string prefix = "level " + std::to_string(i + 1) + "/" + std::to_string(levelCount()) +
                             " pass " + std::to_string(s.pass + 1) + ": ";
  const double levelN2 = levelNorm2(i);

  for (int b = s.band; b < bands; ++b) {
    if (stopRequested(c)) return false;
    const int y0 = b * rows, y1 = std::min(H, y0 + rows);
    const Btf band = st.load(0, y0, W, y1 - y0);
    FitSettings levelSettings = fit_;
    if (!full) levelSettings.lbfgsMemory = h_.fineLbfgsMemory;
    TexelFitter fitter(backend_, band, levelSettings);
    fitter.setBMax(inputMax_);
    const std::size_t first = std::size_t(y0) * W;
    std::vector<double> local(params.begin() + std::ptrdiff_t(first * n),
                              params.begin() + std::ptrdiff_t((first + band.texelCount()) * n));
    // A band is all or nothing: cancelled midway, it is put back as it was,
    // so the state stays one that a resume continues exactly.
    const std::vector<double> savedParams = local;
    const std::vector<double> savedErrors(
        errors.begin() + std::ptrdiff_t(first),
        errors.begin() + std::ptrdiff_t(first + band.texelCount()));
    const std::vector<std::uint8_t> savedValid(
        s.valid.begin() + std::ptrdiff_t(first),
        s.valid.begin() + std::ptrdiff_t(first + band.texelCount()));
    auto restoreBand = [&] {
      std::copy(savedParams.begin(), savedParams.end(), params.begin() + std::ptrdiff_t(first * n));
      std::copy(savedErrors.begin(), savedErrors.end(), errors.begin() + std::ptrdiff_t(first));
      std::copy(savedValid.begin(), savedValid.end(), s.valid.begin() + std::ptrdiff_t(first));
    };
    SmoothnessPrior prior(h_.smoothness, std::vector<std::vector<const double*>>(band.texelCount()),
                          fitter.norm2(), weightSum);
    if (h_.smoothness.any()) fitter.setPrior(&prior);
    for (int colour = 0; colour < colours; ++colour) {
      std::vector<int> texels;
      for (int t = 0; t < band.texelCount(); ++t) {
        const int x = t % W, y = y0 + t / W;
        if ((x % (r + 1)) + (r + 1) * (y % (r + 1)) == colour) texels.push_back(t);
      }
      if (texels.empty()) continue;
      // N'_i(t): valid level-i texels in the window, and the parent (section 5).
      for (int t : texels) {
        auto& nb = prior.neighbours()[std::size_t(t)];
        nb.clear();
        const int x = t % W, y = y0 + t / W;
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) {
            const int qx = x + dx, qy = y + dy;
            if ((dx == 0 && dy == 0) || qx < 0 || qy < 0 || qx >= W || qy >= H) continue;
            const std::size_t q = std::size_t(qy) * W + std::size_t(qx);
            if (s.valid[q]) nb.push_back(params.data() + q * n);
          }
        if (hasParent)
          nb.push_back(parentParams.data() + std::size_t(std::min(y / 2, parentH - 1) * parentW +
                                                         std::min(x / 2, parentW - 1)) *
                                                 n);
      }
      // Candidate starts: the neighbours' current parameters and, in the
      // first pass, the parents of the upsampling window (section 5's
      // upsampling proposes one blend; trying its ingredients as well costs
      // two evaluations each and often starts far closer).
      if (h_.candidates) {
        std::vector<std::vector<const double*>> cands(texels.size());
        for (std::size_t q = 0; q < texels.size(); ++q) {
          const int t = texels[q], x = t % W, y = y0 + t / W;
          // The valid 4-neighbours at this level...
          const int dx4[] = {-1, 1, 0, 0}, dy4[] = {0, 0, -1, 1};
          for (int d = 0; d < 4; ++d) {
            const int qx = x + dx4[d], qy = y + dy4[d];
            if (qx < 0 || qy < 0 || qx >= W || qy >= H) continue;
            const std::size_t g = std::size_t(qy) * W + std::size_t(qx);
            if (s.valid[g]) cands[q].push_back(params.data() + g * n);
          }
          // ...and in the first pass the 2x2 parents nearest to the texel's
          // position (its own and those towards its corner of the parent).
          if (s.pass == 0 && hasParent && s.seed.empty()) {
            const int px = std::min(x / 2, parentW - 1), py = std::min(y / 2, parentH - 1);
            const int sx = x % 2 ? 1 : -1, sy = y % 2 ? 1 : -1;
            for (const auto& [ox, oy] : {std::pair{0, 0}, {sx, 0}, {0, sy}, {sx, sy}}) {
              const int qx = px + ox, qy = py + oy;
              if (qx < 0 || qy < 0 || qx >= parentW || qy >= parentH) continue;
              cands[q].push_back(parentParams.data() +
                                 (std::size_t(qy) * parentW + std::size_t(qx)) * n);
            }
          }
        }
        // In slices, so that progress (and the trace) keeps coming.
        constexpr std::size_t kSlice = 512;
        for (std::size_t q0 = 0; q0 < texels.size(); q0 += kSlice) {
          const std::size_t q1 = std::min(texels.size(), q0 + kSlice);
          fitter.chooseStart(
              {texels.begin() + std::ptrdiff_t(q0), texels.begin() + std::ptrdiff_t(q1)}, local,
              {cands.begin() + std::ptrdiff_t(q0), cands.begin() + std::ptrdiff_t(q1)});
          if (c.progress) {
            HierarchyEvent e;
            e.stage = prefix + "candidate starts";
            e.level = i;
            e.levelCount = levelCount();
            e.pass = s.pass + 1;
            e.texelsDone = b * rows * W + colour * band.texelCount() / colours;
            e.texelsTotal = W * H;
            e.seconds = now();
            e.E = sum(errors);
            e.seRatioPercent = levelN2 > 0 ? 100.0 * e.E / levelN2 : 0.0;
            c.progress(e);
          }
        }
      }
      FitObserver o;
      const int done = b * rows * W;
      o.progress = [&](const FitStatus& f) {
        if (!c.progress) return;
        HierarchyEvent e;
        e.stage = prefix + f.stage;
        e.level = i;
        e.levelCount = levelCount();
        e.pass = s.pass + 1;
        e.texelsDone = done + int(double(f.texelsDone) / f.texelsTotal * texels.size()) +
                       colour * band.texelCount() / colours;
        e.texelsTotal = W * H;
        e.seconds = now();
        // The level's error with the running class at its current SE.
        double E = sum(errors), classNorm = 0.0, classE = 0.0;
        for (int t : texels) {
          classE += errors[first + std::size_t(t)];
          classNorm += fitter.norm2()[std::size_t(t)];
        }
        E += f.seRatioPercent / 100.0 * classNorm - classE;
        e.E = E;
        e.seRatioPercent = levelN2 > 0 ? 100.0 * E / levelN2 : 0.0;
        c.progress(e);
      };
      o.cancelled = [&] { return c.cancelled && c.cancelled(); };
      const FitOutcome out = fitter.refine(texels, local, effort, o);
      if (out.cancelled) {
        restoreBand();  // the band is redone on resume
        return false;
      }
      s.abnormal += out.abnormal;
      std::vector<double> classErrors(std::size_t(band.texelCount()), 0.0);
      for (int t : texels) classErrors[std::size_t(t)] = fitter.lastErrors()[std::size_t(t)];
      // Progress during the rescue and the polish: the level as committed so far,
      // with this class at its errors after the solve (committed only after the
      // end game; without them the trace jumped back to the class's start).
      const auto report = [&](const std::string& stage) {
        if (!c.progress) return;
        HierarchyEvent e;
        e.stage = prefix + stage;
        e.level = i;
        e.levelCount = levelCount();
        e.pass = s.pass + 1;
        e.texelsDone = b * rows * W + (colour + 1) * band.texelCount() / colours;
        e.texelsTotal = W * H;
        e.seconds = now();
        double E = sum(errors);
        for (int t : texels) E += classErrors[std::size_t(t)] - errors[first + std::size_t(t)];
        e.E = E;
        e.seRatioPercent = levelN2 > 0 ? 100.0 * E / levelN2 : 0.0;
        c.progress(e);
      };
      if (!full && s.pass == 0 && h_.rescueFraction > 0.0) {
        if (!rescue(fitter, texels, local, classErrors, report, c)) {
          restoreBand();
          return false;
        }
        if (h_.smoothness.any()) fitter.setPrior(&prior);
      }
      if (!full && h_.polishFraction > 0.0 && h_.fineEffort.lmIterations == 0) {
        // Targeted Levenberg-Marquardt end game on the texels with the largest E_err.
        const std::vector<int> chosen = largestErrors(texels, classErrors, h_.polishFraction);
        FitObserver polishObserver;
        polishObserver.progress = [&](const FitStatus& f) { report("polish: " + f.stage); };
        polishObserver.cancelled = o.cancelled;
        TexelFitter::Effort polishEffort;
        polishEffort.rounds = 0;
        polishEffort.jointIterations = 0;
        polishEffort.lmIterations = h_.polishIterations;
        polishEffort.lmHessianStride = h_.polishHessianStride;
        polishEffort.lmWithPrior = true;
        polishEffort.lmOnBackend = true;
        const FitOutcome po = fitter.refine(chosen, local, polishEffort, polishObserver);
        if (po.cancelled) {
          restoreBand();
          return false;
        }
        // E_err where the polish left each texel: it lowers E_err + E_addl, and
        // E_err alone may rise (the texel's parameters are the polished ones).
        for (int t : chosen) classErrors[std::size_t(t)] = fitter.lastErrors()[std::size_t(t)];
      }
      for (int t : texels) {
        const std::size_t g = first + std::size_t(t);
        std::copy(local.begin() + std::ptrdiff_t(std::size_t(t) * n),
                  local.begin() + std::ptrdiff_t(std::size_t(t + 1) * n),
                  params.begin() + std::ptrdiff_t(g * n));
        errors[g] = classErrors[std::size_t(t)];
        s.valid[g] = 1;
      }
    }
    s.band = b + 1;
    if (s.band < bands && c.checkpoint && now() - lastCheckpoint_ >= c.checkpointSeconds) {
      s.seconds = now();
      lastCheckpoint_ = s.seconds;
      c.checkpoint(s);
    }
  }
  s.band = 0;
  ++s.pass;
  return true;
}

// Targeted effort (HierarchySettings::rescueFraction): the class's texels with
// the largest E_err are fitted again from their own initial guess (section 6.1)
// with the full per-texel effort, without the prior; each keeps the better fit.
bool HierarchicalFitter::rescue(TexelFitter& fitter, const std::vector<int>& texels,
                                std::vector<double>& local, std::vector<double>& errors,
                                const std::function<void(const std::string&)>& progress,
                                const Control& c) {
  const ParameterLayout L = fit_.layout();
  const int n = L.size();
  const std::vector<int> chosen = largestErrors(texels, errors, h_.rescueFraction);
  if (chosen.empty()) return true;
  fitter.setPrior(nullptr);
  FitObserver o;
  o.progress = [&](const FitStatus& f) { progress("rescue: " + f.stage); };
  o.cancelled = [&] { return c.cancelled && c.cancelled(); };
  std::vector<double> trial;
  if (fitter.fit(chosen, trial, o).cancelled) return false;
  const std::vector<double> e = fitter.errors(chosen, trial);
  for (std::size_t q = 0; q < chosen.size(); ++q) {
    const std::size_t t = std::size_t(chosen[q]);
    if (!(e[q] < errors[t])) continue;
    errors[t] = e[q];
    // Its own guess has its own lobe order: put it into the one it replaces.
    if (h_.alignLobes) alignLobes(L, local.data() + t * n, trial.data() + t * n);
    std::copy(trial.begin() + std::ptrdiff_t(t * n), trial.begin() + std::ptrdiff_t((t + 1) * n),
              local.begin() + std::ptrdiff_t(t * n));
  }
  return true;
}

// --no-hierarchy: the finest level only, every texel from its own initial guess.

}  // namespace lobe
