#include "lobe/fit/ModelSelection.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <string>

#include "lobe/btf/Btf.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/util/Error.h"
#include "lobe/util/Log.h"

namespace lobe {

namespace {

// Up to n texels on a regular grid over the finest level (every texel if fewer),
// so the sample sees every part of a non-stationary material.
Btf trialSample(const TexelStore& finest, int n) {
  const int W = finest.width(), H = finest.height();
  std::vector<int> texels;
  if (W * H <= n) {
    texels.resize(std::size_t(W) * H);
    std::iota(texels.begin(), texels.end(), 0);
  } else {
    const int side = std::max(1, int(std::floor(std::sqrt(double(n)))));
    const int nx = std::min(W, side), ny = std::min(H, std::max(1, n / nx));
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int x = int((i + 0.5) * W / nx), y = int((j + 0.5) * H / ny);
        texels.push_back(y * W + x);
      }
  }
  Btf sample(int(texels.size()), 1, finest.sampling());
  for (std::size_t i = 0; i < texels.size(); ++i) finest.abrdf(texels[i], sample.abrdf(int(i)));
  return sample;
}

class Search {
 public:
  Search(const Btf& sample, double target, const FitSettings& base, const SelectionLimits& limits,
         GradientBackend& backend, double inputMax)
      : sample_(sample),
        target_(target),
        base_(base),
        limits_(limits),
        backend_(backend),
        inputMax_(inputMax) {}

  const SelectionTrial& trial(int J, int Np, Parameterization p) {
    for (const SelectionTrial& t : trials_)
      if (t.lobes == J && t.variates == Np && t.parameterization == p) return t;
    FitSettings s = base_;
    // Trials rank configurations; they need not converge as far as the real fit.
    s.jointIterations = std::min(s.jointIterations, 60);
    s.lmIterations = std::min(s.lmIterations, 5);
    s.lobes = J;
    s.variates = Np;
    s.parameterization = p;
    const auto start = std::chrono::steady_clock::now();
    TexelFitter fitter(backend_, sample_, s);
    fitter.setBMax(inputMax_);
    std::vector<int> all(sample_.texelCount());
    std::iota(all.begin(), all.end(), 0);
    std::vector<double> params;
    fitter.fit(all, params);
    const std::vector<double> e = fitter.errors(all, params);
    const double E = std::accumulate(e.begin(), e.end(), 0.0);
    const double N = std::accumulate(fitter.norm2().begin(), fitter.norm2().end(), 0.0);
    SelectionTrial t;
    t.lobes = J;
    t.variates = Np;
    t.parameterization = p;
    t.seRatioPercent = N > 0.0 ? 100.0 * E / N : 0.0;
    t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    t.meets = t.seRatioPercent <= limits_.margin * target_;
    log::info("fit: trial J = " + std::to_string(J) + ", Np = " + std::to_string(Np) + ", " +
              toString(p) + ": SE " + std::to_string(t.seRatioPercent) + " % on " +
              std::to_string(sample_.texelCount()) + " texels (" + std::to_string(t.seconds) +
              " s)");
    trials_.push_back(t);
    return trials_.back();
  }

  // The smallest J in [1, maxLobes] whose trial meets the margin (doubling, then
  // bisection, assuming the error falls with J), or 0 if maxLobes does not. The
  // doubling stops early when even the last doubling's rate of improvement, kept up
  // to maxLobes, would leave the error above the goal: trials cost about J^2, and
  // the largest J are the ones that would be wasted.
  int smallestLobes(int Np, Parameterization p) {
    int lo = 0, hi = 0;  // lo fails (0: none tried), hi meets
    double previous = 0.0;
    for (int J = 1;; J = std::min(2 * J, limits_.maxLobes)) {
      const SelectionTrial& t = trial(J, Np, p);
      if (t.meets) {
        hi = J;
        break;
      }
      if (J == limits_.maxLobes) {
        projected_ = t.seRatioPercent;
        return 0;
      }
      const double goal = limits_.margin * target_;
      // From J = 4 on (three points; the first lobes' gains say little about later ones).
      if (J >= 4 && previous > 0.0 && t.seRatioPercent > 0.0) {
        const double rate = std::min(previous / t.seRatioPercent, 1e6);  // per doubling
        const double doublings = std::log2(double(limits_.maxLobes) / J);
        projected_ = t.seRatioPercent / std::pow(std::max(rate, 1.0), doublings);
        extrapolated_ = true;
        if (projected_ > goal) {
          log::info("fit: J = " + std::to_string(limits_.maxLobes) +
                    " is not expected to reach the target (" + std::to_string(t.seRatioPercent) +
                    " % at J = " + std::to_string(J) + ", falling " + std::to_string(rate) +
                    "x per doubling)");
          return 0;
        }
      }
      previous = t.seRatioPercent;
      lo = J;
    }
    while (hi - lo > 1) {
      const int mid = (lo + hi) / 2;
      (trial(mid, Np, p).meets ? hi : lo) = mid;
    }
    return hi;
  }

  std::vector<SelectionTrial>& trials() { return trials_; }
  // The error expected at maxLobes when smallestLobes gave up (0 if it did not).
  double projected() const { return projected_; }
  bool extrapolated() const { return extrapolated_; }

 private:
  const Btf& sample_;
  double target_;
  FitSettings base_;
  SelectionLimits limits_;
  GradientBackend& backend_;
  double inputMax_;
  std::vector<SelectionTrial> trials_;
  double projected_ = 0.0;
  bool extrapolated_ = false;
};

}  // namespace

int storedNumbers(int lobes, int variates, Parameterization p) {
  const ParameterLayout L{lobes, variates};
  return L.storedCount() - (p == Parameterization::Fixed ? 2 * variates : 0);
}

ModelChoice chooseModel(const TexelStore& finest, double targetSePercent, const FitSettings& base,
                        const SelectionLimits& limits, GradientBackend& backend, double inputMax) {
  if (!(targetSePercent > 0.0)) throw InputError("fit: --target-se must be a positive percentage");
  if (limits.maxLobes < 1 || limits.maxVariates < 1 || limits.maxVariates > 8)
    throw InputError("fit: --max-lobes must be at least 1 and --max-variates in 1..8");
  const Btf sample = trialSample(finest, limits.trialTexels);
  Search search(sample, targetSePercent, base, limits, backend, inputMax);
  const int baseNp = std::min(3, limits.maxVariates);

  ModelChoice choice;
  choice.settings = base;
  int J = search.smallestLobes(baseNp, Parameterization::Optimized);
  int Np = baseNp;
  // maxLobes measured and not enough: more variates (section 7.1: Np may exceed 3),
  // if it came within a factor 2 of the goal. Not after an extrapolation, which is
  // optimistic (the error falls more slowly with J than it did at small J: 8.7 % at
  // J = 4 projected 1.3 % at J = 32, and J = 32 with Np = 4 measured 3.7 % on the
  // default sample), and a J = 32 trial costs minutes.
  choice.projectedSeRatioPercent = search.projected();
  const bool worthVariates =
      !search.extrapolated() && search.projected() <= 2.0 * limits.margin * targetSePercent;
  for (int more = baseNp + 1; J == 0 && worthVariates && more <= limits.maxVariates; ++more)
    if (search.trial(limits.maxLobes, more, Parameterization::Optimized).meets) {
      J = limits.maxLobes;
      Np = more;
    }
  if (J == 0) {
    // The best configuration tried, with the target out of reach.
    const auto& t = search.trials();
    const SelectionTrial best = *std::min_element(
        t.begin(), t.end(),
        [](const auto& a, const auto& b) { return a.seRatioPercent < b.seRatioPercent; });
    choice.settings.lobes = best.lobes;
    choice.settings.variates = best.variates;
    choice.settings.parameterization = best.parameterization;
    choice.trialSeRatioPercent = best.seRatioPercent;
    choice.trials = search.trials();
    return choice;
  }
  // At that J, cheaper configurations: fixed alphas, and one variate fewer.
  struct Candidate {
    int J, Np;
    Parameterization p;
  };
  std::vector<Candidate> cheaper = {{J, Np, Parameterization::Fixed}};
  if (Np == 3) {
    cheaper.push_back({J, 2, Parameterization::Fixed});
    cheaper.push_back({J, 2, Parameterization::Optimized});
  }
  std::sort(cheaper.begin(), cheaper.end(), [](const Candidate& a, const Candidate& b) {
    return storedNumbers(a.J, a.Np, a.p) < storedNumbers(b.J, b.Np, b.p);
  });
  Candidate chosen{J, Np, Parameterization::Optimized};
  for (const Candidate& c : cheaper)
    if (search.trial(c.J, c.Np, c.p).meets) {
      chosen = c;
      break;
    }
  choice.settings.lobes = chosen.J;
  choice.settings.variates = chosen.Np;
  choice.settings.parameterization = chosen.p;
  choice.meetsTarget = true;
  choice.trialSeRatioPercent = search.trial(chosen.J, chosen.Np, chosen.p).seRatioPercent;
  choice.trials = search.trials();
  return choice;
}

}  // namespace lobe
