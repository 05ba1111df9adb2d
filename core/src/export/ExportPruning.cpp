// The export's pruning (docs/EXPORT.md, "Pruning"): the scene profile's
// constants, grey lobes and dropped lobes decided against a tolerance, the
// survivors' mu refitted, and the tolerance scaled back until the budget holds.

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "ExportModelMath.h"
#include "lobe/export/ExportModel.h"
#include "lobe/util/Error.h"

namespace lobe::exports {

using Eigen::MatrixXd;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

// The target of texel t of full mip m: the input, or the full model's rho^.
MatrixXd target(const ExportModel& full, int m, int t, const RefitTargets& targets) {
  if (!targets.input.empty()) return inputTexel(*targets.input[std::size_t(m)], t);
  const ParameterLayout& L = full.layout;
  return rhoHat(L, full.levels[std::size_t(m)].params.data() + std::size_t(t) * L.size(),
                targets.sampling);
}

struct Decisions {
  std::vector<int> kept;                   // project lobes kept
  std::vector<char> constLambda, constXi;  // per kept (j, n)
  std::vector<double> lambdaValue;
  std::vector<Vector3d> xiValue;
  std::vector<int> alphaMode;  // per n: -1 free, 0..2 folded, 3 constant
  std::vector<Vector2d> alphaValue;
};

const char* kFoldNames[3] = {"halfway", "light", "view"};

// One attempt at tolerance scale s (docs/EXPORT.md, "Pruning").
ExportModel attempt(const ExportModel& full, int firstMip, double s, double budget,
                    const std::vector<double>& contribution, const RefitTargets& targets,
                    PruneReport& report) {
  const ParameterLayout& L0 = full.layout;
  const Sampling& S = targets.sampling;
  // Deviations below kExact count as none: acos(1 - 1e-16) is already 1.5e-8, so
  // exactly equal directions measure a few 1e-8 apart (times lambda).
  constexpr double kExact = 1e-6;
  const double tau = s * std::sqrt(budget / 100.0) + kExact;
  Decisions d;
  for (int j = 0; j < L0.J; ++j)
    if (!(contribution[std::size_t(j)] < s * budget)) d.kept.push_back(j);
  if (d.kept.empty())
    d.kept.push_back(
        int(std::max_element(contribution.begin(), contribution.end()) - contribution.begin()));
  const int J = int(d.kept.size()), Np = L0.Np;
  const ParameterLayout L{J, Np};

  // Map statistics over every kept texel of every kept level.
  auto forEachTexel = [&](auto&& f) {
    for (int m = firstMip; m < int(full.levels.size()); ++m) {
      const ExportLevel& l = full.levels[std::size_t(m)];
      for (int t = 0; t < l.width * l.height; ++t) f(l.params.data() + std::size_t(t) * L0.size());
    }
  };
  std::vector<double> lambdaMean(std::size_t(J * Np), 0.0), lambdaAbsMax(std::size_t(J * Np), 0.0);
  std::vector<Vector3d> xiSum(std::size_t(J * Np), Vector3d::Zero());
  std::vector<Vector2d> alphaSum(std::size_t(Np), Vector2d::Zero());
  double lambdaScale = 1.0;
  long count = 0;
  forEachTexel([&](const double* x) {
    ++count;
    for (int a = 0; a < J; ++a)
      for (int n = 0; n < Np; ++n) {
        const std::size_t i = std::size_t(a * Np + n);
        const double lambda = x[L0.lambda(d.kept[std::size_t(a)], n)];
        lambdaMean[i] += lambda;
        lambdaAbsMax[i] = std::max(lambdaAbsMax[i], std::abs(lambda));
        lambdaScale = std::max(lambdaScale, std::abs(lambda));
        xiSum[i] += Vector3d(x + L0.xi(d.kept[std::size_t(a)], n));
      }
    for (int n = 0; n < Np; ++n) alphaSum[std::size_t(n)] += Vector2d(x + L0.alpha(n, 0));
  });
  for (double& v : lambdaMean) v /= double(count);
  std::vector<double> lambdaDev(std::size_t(J * Np), 0.0), xiDev(std::size_t(J * Np), 0.0);
  std::vector<double> alphaDev(std::size_t(Np), 0.0);
  std::vector<std::array<double, 3>> foldDev(std::size_t(Np), {0.0, 0.0, 0.0});
  const Vector2d canonical[3] = {Vector2d(1, 1), Vector2d(1, 0), Vector2d(0, 1)};
  forEachTexel([&](const double* x) {
    for (int a = 0; a < J; ++a)
      for (int n = 0; n < Np; ++n) {
        const std::size_t i = std::size_t(a * Np + n);
        const int j = d.kept[std::size_t(a)];
        // A bandwidth error dl changes the exponent of Eq. (4) by dl (d - 1), |d - 1| <= 2,
        // and so G_j by a factor exp(dl (d - 1)): absolute, whatever lambda is.
        lambdaDev[i] = std::max(lambdaDev[i], 2.0 * std::abs(x[L0.lambda(j, n)] - lambdaMean[i]));
        // A centre turned by theta changes the exponent by about lambda theta.
        const Vector3d xi(x + L0.xi(j, n)), mean = xiSum[i].normalized();
        const double theta = std::acos(std::clamp(xi.normalized().dot(mean), -1.0, 1.0));
        xiDev[i] = std::max(xiDev[i], theta * std::max(1.0, lambdaAbsMax[i]));
      }
    for (int n = 0; n < Np; ++n) {
      const Vector2d a(x + L0.alpha(n, 0));
      alphaDev[std::size_t(n)] =
          std::max(alphaDev[std::size_t(n)], angle2(a, alphaSum[std::size_t(n)]) * lambdaScale);
      for (int c = 0; c < 3; ++c)
        foldDev[std::size_t(n)][std::size_t(c)] = std::max(foldDev[std::size_t(n)][std::size_t(c)],
                                                           angle2(a, canonical[c]) * lambdaScale);
    }
  });
  d.constLambda.resize(std::size_t(J * Np));
  d.constXi.resize(std::size_t(J * Np));
  d.lambdaValue = lambdaMean;
  d.xiValue.resize(std::size_t(J * Np));
  for (std::size_t i = 0; i < std::size_t(J * Np); ++i) {
    d.constLambda[i] = lambdaDev[i] <= tau;
    d.constXi[i] = xiDev[i] <= tau;
    d.xiValue[i] = xiSum[i].normalized();
  }
  d.alphaMode.assign(std::size_t(Np), -1);
  d.alphaValue.resize(std::size_t(Np));
  for (int n = 0; n < Np; ++n) {
    const auto& f = foldDev[std::size_t(n)];
    const int c = int(std::min_element(f.begin(), f.end()) - f.begin());
    if (f[std::size_t(c)] <= tau) {
      d.alphaMode[std::size_t(n)] = c;  // a fixed parameterization (docs/MODEL.md Eq. 12)
      d.alphaValue[std::size_t(n)] = canonical[c];
    } else if (alphaDev[std::size_t(n)] <= tau) {
      d.alphaMode[std::size_t(n)] = 3;
      d.alphaValue[std::size_t(n)] = alphaSum[std::size_t(n)] / double(count);
    }
  }
  // mu is refitted only when the rest of the model changed: a dropped lobe, or a
  // constant that differs somewhere from what it replaces (an exact one, such as
  // the alphas of a fixed-parameterization fit, changes nothing).
  bool structural = J < L0.J;
  for (std::size_t i = 0; i < std::size_t(J * Np); ++i)
    structural = structural || (d.constLambda[i] && lambdaDev[i] > kExact) ||
                 (d.constXi[i] && xiDev[i] > kExact);
  for (int n = 0; n < Np; ++n) {
    const int mode = d.alphaMode[std::size_t(n)];
    structural = structural ||
                 (mode >= 0 && mode < 3 && foldDev[std::size_t(n)][std::size_t(mode)] > kExact) ||
                 (mode == 3 && alphaDev[std::size_t(n)] > kExact);
  }

  // The reduced parameters of every kept texel; mu refitted when the rest changed.
  ExportModel out;
  out.layout = L;
  out.precision = full.precision;
  out.firstMip = firstMip;
  out.lobeOrigin = d.kept;
  std::vector<std::vector<double>> sensitivity;
  for (int m = firstMip; m < int(full.levels.size()); ++m)
    sensitivity.emplace_back(
        std::size_t(full.levels[std::size_t(m)].width * full.levels[std::size_t(m)].height * J));
  for (int m = firstMip; m < int(full.levels.size()); ++m) {
    const ExportLevel& src = full.levels[std::size_t(m)];
    ExportLevel dst{src.width, src.height, src.pyramidLevel,
                    std::vector<double>(std::size_t(src.width * src.height * L.size()))};
    tbb::parallel_for(0, src.width * src.height, [&](int t) {
      const double* x0 = src.params.data() + std::size_t(t) * L0.size();
      double* x = dst.params.data() + std::size_t(t) * L.size();
      for (int a = 0; a < J; ++a) {
        const int j = d.kept[std::size_t(a)];
        for (int c = 0; c < 3; ++c) x[L.mu(a, c)] = x0[L0.mu(j, c)];
        for (int n = 0; n < Np; ++n) {
          const std::size_t i = std::size_t(a * Np + n);
          for (int k = 0; k < 3; ++k)
            x[L.xi(a, n) + k] = d.constXi[i] ? d.xiValue[i][k] : x0[L0.xi(j, n) + k];
          x[L.lambda(a, n)] = d.constLambda[i] ? d.lambdaValue[i] : x0[L0.lambda(j, n)];
        }
      }
      for (int n = 0; n < Np; ++n)
        for (int k = 0; k < 2; ++k)
          x[L.alpha(n, k)] = d.alphaMode[std::size_t(n)] >= 0 ? d.alphaValue[std::size_t(n)][k]
                                                              : x0[L0.alpha(n, k)];
      const MatrixXd G = lobeValues(L, x, S);
      if (structural) {
        const MatrixXd y = target(full, m, t, targets);
        std::vector<float> yf(std::size_t(y.rows()) * 3);
        for (int k = 0; k < int(y.rows()); ++k)
          for (int c = 0; c < 3; ++c) yf[std::size_t(3 * k + c)] = float(y(k, c));
        const MatrixXd mu = refitMu(G, S, yf.data());
        for (int a = 0; a < J; ++a)
          for (int c = 0; c < 3; ++c) x[L.mu(a, c)] = mu(a, c);
      }
      // Sensitivities for the coefficient maps below: a change dmu_jc moves rho^_c by
      // dmu_jc G_j, i.e. by |dmu| gNorm_j against the texel's rmsNorm (weighted norms).
      MatrixXd mu(J, 3);
      for (int a = 0; a < J; ++a)
        for (int c = 0; c < 3; ++c) mu(a, c) = x[L.mu(a, c)];
      const MatrixXd rho = G * mu;
      double r2 = 0.0;
      Eigen::VectorXd g2 = Eigen::VectorXd::Zero(J);
      for (int k = 0; k < S.pairCount(); ++k) {
        const double w = S.weight(k);
        r2 += w * rho.row(k).squaredNorm() / 3.0;
        g2 += w * G.row(k).transpose().cwiseAbs2();
      }
      for (int a = 0; a < J; ++a)
        sensitivity[std::size_t(m - firstMip)][std::size_t(t * J + a)] =
            r2 > 0 ? std::sqrt(g2[a] / r2) : 0.0;
    });
    out.levels.push_back(std::move(dst));
  }

  // Grey and constant coefficient maps, decided on the refitted values.
  // Deviations are relative changes of rho^ (the sensitivities above), worst texel.
  std::vector<double> greyDev(std::size_t(J), 0.0);
  std::vector<Eigen::Vector3d> muMean(std::size_t(J), Vector3d::Zero());
  std::vector<Eigen::Vector3d> muDev(std::size_t(J), Vector3d::Zero());
  long n = 0;
  for (const ExportLevel& l : out.levels)
    for (int t = 0; t < l.width * l.height; ++t, ++n) {
      const double* x = l.params.data() + std::size_t(t) * L.size();
      for (int a = 0; a < J; ++a) muMean[std::size_t(a)] += Vector3d(x + L.mu(a, 0));
    }
  for (auto& m : muMean) m /= double(n);
  for (std::size_t li = 0; li < out.levels.size(); ++li) {
    const ExportLevel& l = out.levels[li];
    for (int t = 0; t < l.width * l.height; ++t) {
      const double* x = l.params.data() + std::size_t(t) * L.size();
      for (int a = 0; a < J; ++a) {
        const Vector3d mu(x + L.mu(a, 0));
        const double g = sensitivity[li][std::size_t(t * J + a)];
        greyDev[std::size_t(a)] =
            std::max(greyDev[std::size_t(a)], (mu.array() - mu.mean()).abs().maxCoeff() * g);
        muDev[std::size_t(a)] =
            muDev[std::size_t(a)].cwiseMax(((mu - muMean[std::size_t(a)]).cwiseAbs() * g).eval());
      }
    }
  }
  std::vector<char> grey(static_cast<std::size_t>(J));
  out.source.assign(std::size_t(L.size()), ParameterSource{0, 0.0});
  for (int a = 0; a < J; ++a) {
    grey[std::size_t(a)] = greyDev[std::size_t(a)] <= tau;
    const double greyMean = muMean[std::size_t(a)].mean();
    // A grey lobe is constant when its one value is: the grey error plus its spread.
    const bool allConst =
        grey[std::size_t(a)] && muDev[std::size_t(a)].maxCoeff() + greyDev[std::size_t(a)] <= tau;
    for (int c = 0; c < 3; ++c) {
      ParameterSource& src = out.source[std::size_t(L.mu(a, c))];
      if (allConst || (!grey[std::size_t(a)] && muDev[std::size_t(a)][c] <= tau))
        src = {-1, allConst ? greyMean : muMean[std::size_t(a)][c]};
    }
  }
  for (int a = 0; a < J; ++a)
    for (int nn = 0; nn < Np; ++nn) {
      const std::size_t i = std::size_t(a * Np + nn);
      if (d.constXi[i])
        for (int k = 0; k < 3; ++k)
          out.source[std::size_t(L.xi(a, nn) + k)] = {-1, d.xiValue[i][k]};
      if (d.constLambda[i]) out.source[std::size_t(L.lambda(a, nn))] = {-1, d.lambdaValue[i]};
    }
  for (int nn = 0; nn < Np; ++nn)
    if (d.alphaMode[std::size_t(nn)] >= 0)
      for (int k = 0; k < 2; ++k)
        out.source[std::size_t(L.alpha(nn, k))] = {-1, d.alphaValue[std::size_t(nn)][k]};
  // Constants are stored at the export's precision too: the shader's literals are
  // then exactly the numbers the budget was measured with (and a half-float
  // renderer reads the same ones).
  for (ParameterSource& src : out.source)
    if (src.slot < 0) src.value = roundTo(out.precision, src.value);
  assignSlots(out, grey);

  // As stored: constants everywhere they apply, grey lobes once, slots rounded.
  for (ExportLevel& l : out.levels)
    for (int t = 0; t < l.width * l.height; ++t) {
      double* x = l.params.data() + std::size_t(t) * L.size();
      for (int a = 0; a < J; ++a)
        if (grey[std::size_t(a)]) {
          const double g = Vector3d(x + L.mu(a, 0)).mean();
          for (int c = 0; c < 3; ++c) x[L.mu(a, c)] = g;
        }
      for (int a = 0; a < J; ++a)
        for (int nn = 0; nn < Np; ++nn) {  // unit centres before rounding, as quantiseToHalf
          double* xi = x + L.xi(a, nn);
          const double norm = Vector3d(xi).norm();
          if (norm > 0 && !d.constXi[std::size_t(a * Np + nn)])
            for (int k = 0; k < 3; ++k) xi[k] /= norm;
        }
      for (int i = 0; i < L.size(); ++i) {
        const ParameterSource& src = out.source[std::size_t(i)];
        x[i] = src.slot < 0 ? src.value : roundTo(out.precision, x[i]);
      }
    }

  report = PruneReport{};
  report.lobeContribution = contribution;
  for (int j = 0; j < L0.J; ++j)
    if (std::find(d.kept.begin(), d.kept.end(), j) == d.kept.end())
      report.droppedLobes.push_back(j);
  for (int i = 0; i < L.size(); ++i)
    if (out.source[std::size_t(i)].slot < 0 && i < L.alphaOffset())
      report.constantMaps.push_back(out.parameterName(i));
  for (int a = 0; a < J; ++a)
    if (grey[std::size_t(a)]) report.greyLobes.push_back("lobe" + std::to_string(a));
  for (int nn = 0; nn < Np; ++nn) {
    const int mode = d.alphaMode[std::size_t(nn)];
    if (mode >= 0 && mode < 3) report.foldedAlphas.push_back({nn, kFoldNames[mode]});
    if (mode == 3) {
      report.constantMaps.push_back(out.parameterName(L.alpha(nn, 0)));
      report.constantMaps.push_back(out.parameterName(L.alpha(nn, 1)));
    }
  }
  for (int m = 0; m < firstMip; ++m) report.droppedMips.push_back(m);
  report.toleranceScale = s;
  report.refitAgainstInput = !targets.input.empty();
  return out;
}

}  // namespace

ExportModel pruneModel(const ExportModel& full, const SceneProfile& profile,
                       const RefitTargets& targets, PruneReport& report) {
  const int mips = int(full.levels.size());
  const int firstMip = profile.finestMipNeeded();
  if (firstMip >= mips)
    throw InputError(profile.path +
                     ": max_texel_density: " + std::to_string(profile.maxTexelDensity) +
                     " needs mip " + std::to_string(firstMip) + ", beyond the pyramid's " +
                     std::to_string(mips) + " mip levels (0.." + std::to_string(mips - 1) + ")");
  const ParameterLayout& L0 = full.layout;
  const Sampling& S = targets.sampling;
  const double budget = profile.errorBudgetPercent;

  // Each lobe's share of rho^, per texel: sum_k w ||mu_j G_j||^2 / sum_k w ||rho^||^2
  // (percent), its maximum over the kept texels ("under the budget everywhere").
  std::vector<double> contribution(std::size_t(L0.J), 0.0);
  for (int m = firstMip; m < mips; ++m) {
    const ExportLevel& l = full.levels[std::size_t(m)];
    std::vector<std::vector<double>> share(std::size_t(l.width * l.height));
    tbb::parallel_for(0, l.width * l.height, [&](int t) {
      const double* x = l.params.data() + std::size_t(t) * L0.size();
      const MatrixXd G = lobeValues(L0, x, S);
      MatrixXd mu(L0.J, 3);
      for (int j = 0; j < L0.J; ++j)
        for (int c = 0; c < 3; ++c) mu(j, c) = x[L0.mu(j, c)];
      const MatrixXd rho = G * mu;
      double total = 0.0;
      std::vector<double> e(std::size_t(L0.J), 0.0);
      for (int k = 0; k < S.pairCount(); ++k) {
        const double w = S.weight(k);
        total += w * rho.row(k).squaredNorm();
        for (int j = 0; j < L0.J; ++j)
          e[std::size_t(j)] += w * G(k, j) * G(k, j) * mu.row(j).squaredNorm();
      }
      for (double& v : e) v = percent(v, total);
      share[std::size_t(t)] = std::move(e);
    });
    for (const auto& e : share)
      for (int j = 0; j < L0.J; ++j)
        contribution[std::size_t(j)] = std::max(contribution[std::size_t(j)], e[std::size_t(j)]);
  }

  // The tolerance scale s (docs/EXPORT.md, "Pruning"): the largest s, to within a
  // factor 2^(1/4), whose result keeps the budget on every kept level. s = 0 leaves
  // only exact constants and lobes that contribute nothing, and always passes.
  // Refitting against the input can move mu away from the full model by the full
  // model's own misfit; when that breaks the budget, refit against the model.
  auto tryScale = [&](double s, PruneReport& r, double& worst) {
    auto measure = [&](const ExportModel& c) {
      double w = 0.0;
      for (int level = 0; level < int(c.levels.size()); ++level)
        w = std::max(w, levelErrors(c, full, level, RefitTargets{S, {}}).seVsFullPercent);
      return w;
    };
    ExportModel candidate = attempt(full, firstMip, s, budget, contribution, targets, r);
    worst = measure(candidate);
    if (worst > budget && !targets.input.empty()) {
      PruneReport r2;
      ExportModel c2 = attempt(full, firstMip, s, budget, contribution, RefitTargets{S, {}}, r2);
      const double w2 = measure(c2);
      if (w2 < worst) candidate = std::move(c2), r = r2, worst = w2;
    }
    r.seVsFullPercent = worst;
    return candidate;
  };
  double worst = 0.0;
  PruneReport r;
  if (budget <= 0.0) {
    ExportModel m = tryScale(0.0, r, worst);
    report = r;
    return m;
  }
  // Bracket: double from 1 while it passes (up to 2^12), halve while it fails
  // (down to 2^-12, then 0).
  double pass = -1.0, fail = -1.0;
  ExportModel best;
  PruneReport bestReport;
  for (double s = 1.0;;) {
    ExportModel m = tryScale(s, r, worst);
    if (worst <= budget) {
      pass = s, best = std::move(m), bestReport = r;
      if (fail > 0 || s >= 4096.0) break;
      s *= 2.0;
    } else {
      fail = s;
      if (pass >= 0) break;
      if (s < 1.0 / 4096) {
        pass = 0.0, best = tryScale(0.0, bestReport, worst);
        break;
      }
      s *= 0.5;
    }
  }
  // Refine between the bracket's ends: two geometric bisections.
  for (int i = 0; i < 2 && pass > 0 && fail > 0; ++i) {
    const double s = std::sqrt(pass * fail);
    ExportModel m = tryScale(s, r, worst);
    if (worst <= budget)
      pass = s, best = std::move(m), bestReport = r;
    else
      fail = s;
  }
  report = bestReport;
  return best;
}

}  // namespace lobe::exports
