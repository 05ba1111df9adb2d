#include "lobe/export/ExportModel.h"

#include <Imath/half.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "ExportModelMath.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/model/CoefficientSolve.h"
#include "lobe/model/LobeProduct.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/project/Project.h"
#include "lobe/util/Error.h"

namespace lobe::exports {

using Eigen::MatrixXd;
using Eigen::Vector3d;

namespace {
const char* kChannelRgb[3] = {"R", "G", "B"};
const char* kAxis[3] = {"X", "Y", "Z"};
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

}  // namespace lobe::exports
