#include "lobe/export/ExportModel.h"

#include <Imath/half.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "lobe/btf/TexelStore.h"
#include "lobe/model/CoefficientSolve.h"
#include "lobe/model/LobeProduct.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/project/Project.h"
#include "lobe/util/Error.h"

namespace lobe::exports {

namespace {

using Eigen::MatrixXd;
using Eigen::Vector2d;
using Eigen::Vector3d;

double roundTo(Precision p, double v) {
  return p == Precision::Half ? double(float(Imath::half(float(v)))) : double(float(v));
}

const char* kChannelRgb[3] = {"R", "G", "B"};
const char* kAxis[3] = {"X", "Y", "Z"};

// rho^ (K x 3) of one texel: Eq. (8) as G mu.
MatrixXd rhoHat(const ParameterLayout& L, const double* x, const Sampling& S) {
  MatrixXd mu(L.J, 3);
  for (int j = 0; j < L.J; ++j)
    for (int c = 0; c < 3; ++c) mu(j, c) = x[L.mu(j, c)];
  return lobeValues(L, x, S) * mu;
}

// Error sums of a over b (K x 3 each, weighted by w_k).
void addSums(const MatrixXd& a, const MatrixXd& b, const Sampling& S, double& err, double& ref) {
  for (int k = 0; k < int(a.rows()); ++k) {
    const double w = S.weight(k);
    err += w * (a.row(k) - b.row(k)).squaredNorm();
    ref += w * b.row(k).squaredNorm();
  }
}

double percent(double err, double ref) {
  if (ref <= 0) return err > 0 ? 100.0 : 0.0;  // docs/MODEL.md: black texels never divide by zero
  return 100.0 * err / ref;
}

MatrixXd inputTexel(const TexelStore& store, int t) {
  std::vector<float> y(store.stride());
  store.abrdf(t, y.data());
  MatrixXd m(store.pairCount(), 3);
  for (int k = 0; k < store.pairCount(); ++k)
    for (int c = 0; c < 3; ++c) m(k, c) = y[std::size_t(k) * 3 + std::size_t(c)];
  return m;
}

// Angle between two 2-vectors (pi when either is zero: no direction to agree with).
double angle2(const Vector2d& a, const Vector2d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na <= 0 || nb <= 0) return M_PI;
  return std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0));
}

}  // namespace

const char* toString(Category c) {
  switch (c) {
    case Category::Coefficients:
      return "coefficients";
    case Category::Centres:
      return "centres";
    case Category::Alphas:
      return "alphas";
  }
  return "?";
}

int ExportModel::layers(Category c) const {
  const auto n =
      std::count_if(slots.begin(), slots.end(), [c](const Slot& s) { return s.category == c; });
  return int((n + 3) / 4);
}

std::size_t ExportModel::textureBytes() const {
  std::size_t texels = 0;
  for (const ExportLevel& l : levels) texels += std::size_t(l.width) * std::size_t(l.height);
  return slots.size() * texels * (precision == Precision::Half ? 2 : 4);
}

std::string ExportModel::parameterName(int i) const {
  const ParameterLayout& L = layout;
  if (i < L.xiOffset()) return "lobe" + std::to_string(i / 3) + ".mu." + kChannelRgb[i % 3];
  if (i < L.lambdaOffset()) {
    const int r = i - L.xiOffset(), jn = r / 3;
    return "lobe" + std::to_string(jn / L.Np) + ".centre" + std::to_string(jn % L.Np) + "." +
           kAxis[r % 3];
  }
  if (i < L.alphaOffset()) {
    const int jn = i - L.lambdaOffset();
    return "lobe" + std::to_string(jn / L.Np) + ".centre" + std::to_string(jn % L.Np) + ".lambda";
  }
  const int r = i - L.alphaOffset();
  return "alpha" + std::to_string(r / 2) + (r % 2 == 0 ? ".light" : ".view");
}

std::vector<ExportLevel> projectMips(const Project& project) {
  const ParameterLayout L = project.settings.layout();
  const int pyramidLevels = int(project.levels.size()) + 1;
  std::vector<ExportLevel> mips;
  mips.push_back({project.width, project.height, pyramidLevels - 1, project.params});
  for (int i = int(project.levels.size()) - 1; i >= 0; --i) {
    const ProjectLevel& l = project.levels[std::size_t(i)];
    const ExportLevel& finer = mips.back();
    // GL's chain (gpu/ParameterMips.h): an odd edge leaves it.
    if (l.width != std::max(1, finer.width / 2) || l.height != std::max(1, finer.height / 2)) break;
    mips.push_back({l.width, l.height, i, l.params});
  }
  for (ExportLevel& m : mips) {
    if (m.params.size() != std::size_t(m.width) * std::size_t(m.height) * std::size_t(L.size()))
      throw InputError("project level " + std::to_string(m.pyramidLevel) + " holds " +
                       std::to_string(m.params.size()) + " numbers, expected " +
                       std::to_string(m.width * m.height * L.size()));
    m.params = quantiseToHalf(L, m.params);
  }
  return mips;
}

// Assigns slots to every parameter whose source is not a constant, in layout order:
// mu j-major (a grey lobe once), then per (j, n) the centre xyz and lambda (the
// renderer's (xiHat, lambda) texel when nothing is constant), then the alphas.
void assignSlots(ExportModel& m, const std::vector<char>& greyLobe) {
  const ParameterLayout& L = m.layout;
  int count[kCategoryCount] = {0, 0, 0};
  m.slots.clear();
  auto add = [&](Category c, const std::string& name) {
    const int n = count[int(c)]++;
    m.slots.push_back({c, n / 4, n % 4, name});
    return int(m.slots.size()) - 1;
  };
  for (int j = 0; j < L.J; ++j) {
    if (greyLobe[std::size_t(j)] && m.source[std::size_t(L.mu(j, 0))].slot >= 0) {
      const int s = add(Category::Coefficients, "lobe" + std::to_string(j) + ".mu.Y");
      for (int c = 0; c < 3; ++c) m.source[std::size_t(L.mu(j, c))].slot = s;
      continue;
    }
    for (int c = 0; c < 3; ++c)
      if (m.source[std::size_t(L.mu(j, c))].slot >= 0)
        m.source[std::size_t(L.mu(j, c))].slot =
            add(Category::Coefficients, m.parameterName(L.mu(j, c)));
  }
  for (int j = 0; j < L.J; ++j)
    for (int n = 0; n < L.Np; ++n) {
      for (int a = 0; a < 3; ++a) {
        ParameterSource& s = m.source[std::size_t(L.xi(j, n) + a)];
        if (s.slot >= 0) s.slot = add(Category::Centres, m.parameterName(L.xi(j, n) + a));
      }
      ParameterSource& s = m.source[std::size_t(L.lambda(j, n))];
      if (s.slot >= 0) s.slot = add(Category::Centres, m.parameterName(L.lambda(j, n)));
    }
  for (int i = L.alphaOffset(); i < L.size(); ++i) {
    ParameterSource& s = m.source[std::size_t(i)];
    if (s.slot >= 0) s.slot = add(Category::Alphas, m.parameterName(i));
  }
}

ExportModel fullModel(const ParameterLayout& layout, std::vector<ExportLevel> mips,
                      Precision precision) {
  ExportModel m;
  m.layout = layout;
  m.precision = precision;
  m.lobeOrigin.resize(std::size_t(layout.J));
  std::iota(m.lobeOrigin.begin(), m.lobeOrigin.end(), 0);
  m.source.assign(std::size_t(layout.size()), ParameterSource{0, 0.0});
  assignSlots(m, std::vector<char>(std::size_t(layout.J), 0));
  for (ExportLevel& l : mips)
    for (double& v : l.params) v = roundTo(precision, v);
  m.levels = std::move(mips);
  return m;
}

MatrixXd lobeValues(const ParameterLayout& L, const double* x, const Sampling& S) {
  const int K = S.pairCount();
  const model::UnitCentres xi(L, x);
  MatrixXd G(K, L.J);
  std::vector<Vector3d> psi(std::size_t(L.Np));
  std::vector<double> row(static_cast<std::size_t>(L.J));
  for (int k = 0; k < K; ++k) {
    for (int n = 0; n < L.Np; ++n)  // Eq. (12)
      psi[std::size_t(n)] =
          model::psi(x[L.alpha(n, 0)], x[L.alpha(n, 1)], S.light(k).w, S.view(k).w);
    model::lobeProducts(L, x, xi, psi.data(), row.data());  // Eq. (4)
    for (int j = 0; j < L.J; ++j) G(k, j) = row[std::size_t(j)];
  }
  return G;
}

MatrixXd refitMu(const MatrixXd& G, const Sampling& S, const float* y) {
  const int K = int(G.rows());
  Eigen::VectorXd w(K);
  MatrixXd T(K, 3);
  for (int k = 0; k < K; ++k) {
    w[k] = S.weight(k);
    for (int c = 0; c < 3; ++c) T(k, c) = double(y[3 * k + c]);
  }
  const model::CoefficientSystem system = model::coefficientSystem(G, w, T);
  // Two lobes made alike by a constant centre make A nearly singular, and the exact
  // solution then cancels huge opposite coefficients that half precision cannot
  // store. A ridge of 1e-6 of the mean diagonal bounds them; on well-conditioned
  // lobes it moves mu by about 1e-6 relative, far below half's 2^-11.
  return model::solveCoefficients(system.A, system.B, 1e-6);
}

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

LevelErrors levelErrors(const ExportModel& model, const ExportModel& full, int level,
                        const RefitTargets& targets) {
  const int m = level + model.firstMip - full.firstMip;
  const ExportLevel& a = model.levels[std::size_t(level)];
  const ExportLevel& b = full.levels[std::size_t(m)];
  const int texels = a.width * a.height;
  const bool withInput = !targets.input.empty();
  std::vector<std::array<double, 6>> sums(static_cast<std::size_t>(texels));
  tbb::parallel_for(0, texels, [&](int t) {
    const MatrixXd ra = rhoHat(model.layout, a.params.data() + std::size_t(t) * model.layout.size(),
                               targets.sampling);
    const MatrixXd rb = rhoHat(full.layout, b.params.data() + std::size_t(t) * full.layout.size(),
                               targets.sampling);
    std::array<double, 6>& s = sums[std::size_t(t)];
    s.fill(0.0);
    addSums(ra, rb, targets.sampling, s[0], s[1]);
    if (withInput) {
      const MatrixXd y = inputTexel(*targets.input[std::size_t(m)], t);
      addSums(rb, y, targets.sampling, s[2], s[3]);
      addSums(ra, y, targets.sampling, s[4], s[5]);
    }
  });
  std::array<double, 6> total{};
  for (const auto& s : sums)  // fixed order: deterministic
    for (std::size_t i = 0; i < 6; ++i) total[i] += s[i];
  LevelErrors e;
  e.seVsFullPercent = percent(total[0], total[1]);
  if (withInput) {
    e.seFullVsInputPercent = percent(total[2], total[3]);
    e.seVsInputPercent = percent(total[4], total[5]);
  }
  return e;
}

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
