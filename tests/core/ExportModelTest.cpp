// The export's model pieces (core/export): lobe values and the mu refit against
// the independent reference (model::evaluate, the Gauss-Newton normal equations),
// scene profile parsing with its one-line errors, and pruning that keeps its
// budget when measured with model::evaluate.

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/export/ExportImporter.h"
#include "lobe/export/ExportModel.h"
#include "lobe/export/Exporter.h"
#include "lobe/export/SceneProfile.h"
#include "lobe/fit/GaussNewtonSystem.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/project/Project.h"
#include "lobe/util/Error.h"

namespace lobe::exports {
namespace {

using Eigen::Vector3d;

// A sparse sampling (every 7th UBO2003 direction) keeps these tests fast.
Sampling smallSampling() {
  const auto all = Sampling::ubo2003Directions();
  std::vector<Direction> some;
  for (std::size_t i = 0; i < all.size(); i += 7) some.push_back(all[i]);
  return Sampling(some, some);
}

std::vector<double> randomTexel(const ParameterLayout& L, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> x(std::size_t(L.size()));
  for (int j = 0; j < L.J; ++j) {
    for (int c = 0; c < 3; ++c) x[std::size_t(L.mu(j, c))] = 0.5 + 0.4 * u(rng);
    for (int n = 0; n < L.Np; ++n) {
      const Vector3d xi = Vector3d(0.4 * u(rng), 0.4 * u(rng), 1.0).normalized();
      for (int a = 0; a < 3; ++a) x[std::size_t(L.xi(j, n) + a)] = xi[a];
      x[std::size_t(L.lambda(j, n))] = 2.0 + 10.0 * (1.0 + u(rng));
    }
  }
  const double alpha[3][2] = {{1, 1}, {1, 0}, {0, 1}};
  for (int n = 0; n < L.Np; ++n)
    for (int i = 0; i < 2; ++i) x[std::size_t(L.alpha(n, i))] = alpha[n % 3][i] + 0.2 * u(rng);
  return x;
}

TEST(ExportModel, LobeValuesTimesMuIsTheReferenceModel) {
  const ParameterLayout L{4, 3};
  const Sampling S = smallSampling();
  std::mt19937 rng(3);
  const std::vector<double> x = randomTexel(L, rng);
  const Eigen::MatrixXd G = lobeValues(L, x.data(), S);
  for (int k = 0; k < S.pairCount(); ++k) {
    const Vector3d ref = model::evaluate(L, x.data(), S.light(k).w, S.view(k).w);
    for (int c = 0; c < 3; ++c) {
      double v = 0.0;
      for (int j = 0; j < L.J; ++j) v += G(k, j) * x[std::size_t(L.mu(j, c))];
      EXPECT_NEAR(v, ref[c], 1e-12 * (1.0 + std::abs(ref[c])));
    }
  }
}

TEST(ExportModel, RefitMuIsTheGaussNewtonStepOfTheMuBlock) {
  // E_err is quadratic in mu (Eq. 10), so one Gauss-Newton step over the mu block
  // from any start lands on the least-squares mu: the refit must equal it.
  const ParameterLayout L{3, 3};
  const Sampling S = smallSampling();
  std::mt19937 rng(5);
  std::vector<double> x = randomTexel(L, rng);
  Btf target(1, 1, S);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < S.pairCount(); ++k)
    for (int c = 0; c < 3; ++c) target.at(0, k, c) = float(0.2 + u(rng));
  const Eigen::MatrixXd mu = refitMu(lobeValues(L, x.data(), S), S, target.abrdf(0));

  std::vector<int> free;
  for (int i = 0; i < 3 * L.J; ++i) free.push_back(L.mu(i / 3, i % 3));
  Eigen::MatrixXd H;
  Eigen::VectorXd g;
  gaussNewtonSystem(target, 0, L, x.data(), free, H, g);
  const Eigen::VectorXd step = H.ldlt().solve(g);
  std::vector<double> xNewton = x, xRefit = x;
  for (int j = 0; j < L.J; ++j)
    for (int c = 0; c < 3; ++c) {
      const double newton = x[std::size_t(L.mu(j, c))] - step[3 * j + c];
      xNewton[std::size_t(L.mu(j, c))] = newton;
      xRefit[std::size_t(L.mu(j, c))] = mu(j, c);
      // The refit's ridge (1e-6 of the mean diagonal) moves ill-conditioned
      // directions a little: 1e-3 relative here, where lobes overlap strongly.
      EXPECT_NEAR(mu(j, c), newton, 1e-3 * (1.0 + std::abs(newton))) << j << " " << c;
    }
  // And its E_err is the least-squares minimum to 1e-6.
  const double eNewton = model::objective(L, xNewton.data(), S, target.abrdf(0), nullptr);
  const double eRefit = model::objective(L, xRefit.data(), S, target.abrdf(0), nullptr);
  const double eStart = model::objective(L, x.data(), S, target.abrdf(0), nullptr);
  EXPECT_LT(eNewton, eStart);
  EXPECT_LE(eRefit, eNewton * (1.0 + 1e-6));
}

std::string writeProfile(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("lobe-export-core-" + name + ".json");
  std::ofstream(p) << text;
  return p.string();
}

TEST(SceneProfile, ReadsEveryKey) {
  const std::string path =
      writeProfile("good", R"({"max_texel_density": 0.25, "error_budget_percent": 0.5, "lights": 2,
                  "surface_larger_than_sample": true, "precision": "float"})");
  const SceneProfile p = parseSceneProfile(path);
  EXPECT_DOUBLE_EQ(p.maxTexelDensity, 0.25);
  EXPECT_DOUBLE_EQ(p.errorBudgetPercent, 0.5);
  EXPECT_EQ(p.lights, 2);
  EXPECT_TRUE(p.surfaceLargerThanSample);
  EXPECT_EQ(p.precision, Precision::Float);
  EXPECT_EQ(p.finestMipNeeded(), 2);
  SceneProfile q;
  q.maxTexelDensity = 1.0;
  EXPECT_EQ(q.finestMipNeeded(), 0);
  q.maxTexelDensity = 0.3;  // a pixel spans 3.3 texels: lod 1.74, mips 1 and 2
  EXPECT_EQ(q.finestMipNeeded(), 1);
  q.maxTexelDensity = 4.0;  // magnified: the finest mip
  EXPECT_EQ(q.finestMipNeeded(), 0);
  // A synthesized size implies a surface larger than the sample.
  const SceneProfile s = parseSceneProfile(
      writeProfile("synthesis", R"({"synthesis_size": [96, 64], "synthesis_seed": 7})"));
  EXPECT_TRUE(s.surfaceLargerThanSample);
  EXPECT_EQ(s.synthesisWidth, 96);
  EXPECT_EQ(s.synthesisHeight, 64);
  EXPECT_EQ(s.synthesisSeed, 7u);
}

TEST(SceneProfile, BadKeysAndValuesNameTheFileAndKey) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"error_budget": 1})", "error_budget"},
      {R"({"error_budget_percent": -1})", "error_budget_percent"},
      {R"({"max_texel_density": 0})", "max_texel_density"},
      {R"({"lights": 9})", "lights"},
      {R"({"precision": "double"})", "precision"},
      {R"({"surface_larger_than_sample": 1})", "surface_larger_than_sample"},
      {R"({"synthesis_size": [0, 64]})", "synthesis_size"},
      {R"({"synthesis_size": [64]})", "synthesis_size"},
      {R"({"synthesis_size": [64, 64], "surface_larger_than_sample": false})", "synthesis_size"},
      {R"({"synthesis_seed": -3})", "synthesis_seed"}};
  int i = 0;
  for (const auto& [text, key] : bad) {
    const std::string path = writeProfile("bad" + std::to_string(i++), text);
    try {
      parseSceneProfile(path);
      ADD_FAILURE() << text << " was accepted";
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(path + ": " + key + ":", 0), 0u) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
  EXPECT_THROW(parseSceneProfile(writeProfile("notjson", "{")), InputError);
  EXPECT_THROW(parseSceneProfile("/nonexistent/scene.json"), InputError);
}

// A 4 x 4 pyramid whose lobe 2 is grey with constant bandwidths (to 1e-3) and lobe
// 3 negligible.
std::vector<ExportLevel> prunableMips(const ParameterLayout& L) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<ExportLevel> mips;
  int level = 2;
  for (int s = 4; s >= 1; s /= 2, --level) {
    ExportLevel m{s, s, level, std::vector<double>(std::size_t(s * s * L.size()))};
    for (int t = 0; t < s * s; ++t) {
      std::vector<double> x = randomTexel(L, rng);
      const double g = 0.4 + 0.1 * u(rng);
      for (int c = 0; c < 3; ++c) {
        x[std::size_t(L.mu(2, c))] = g * (1.0 + 1e-3 * u(rng));
        x[std::size_t(L.mu(3, c))] *= 1e-4;
      }
      for (int n = 0; n < L.Np; ++n) x[std::size_t(L.lambda(2, n))] = 6.0 + 1e-3 * u(rng);
      std::copy(x.begin(), x.end(), m.params.begin() + std::ptrdiff_t(t * L.size()));
    }
    mips.push_back(std::move(m));
  }
  return mips;
}

// SE ratio (percent) of a against b on one level, with model::evaluate.
double referenceSe(const ExportModel& a, const ExportModel& b, int level, const Sampling& S) {
  const ExportLevel& la = a.levels[std::size_t(level)];
  const ExportLevel& lb = b.levels[std::size_t(level + a.firstMip - b.firstMip)];
  double err = 0.0, ref = 0.0;
  for (int t = 0; t < la.width * la.height; ++t)
    for (int k = 0; k < S.pairCount(); ++k) {
      const Vector3d ra = model::evaluate(a.layout, la.params.data() + t * a.layout.size(),
                                          S.light(k).w, S.view(k).w);
      const Vector3d rb = model::evaluate(b.layout, lb.params.data() + t * b.layout.size(),
                                          S.light(k).w, S.view(k).w);
      err += (ra - rb).squaredNorm();
      ref += rb.squaredNorm();
    }
  return 100.0 * err / ref;
}

TEST(ExportModel, PruningLeavesOutWhatTheBudgetAllowsAndKeepsIt) {
  const ParameterLayout L{4, 3};
  const Sampling S = smallSampling();
  const ExportModel full = fullModel(L, prunableMips(L));
  EXPECT_EQ(int(full.slots.size()), 3 * 4 + 4 * 4 * 3 + 2 * 3);  // mu, (xyz, lambda), alphas
  SceneProfile profile;
  profile.path = "scene.json";
  profile.errorBudgetPercent = 0.2;
  PruneReport report;
  const ExportModel pruned = pruneModel(full, profile, RefitTargets{S, {}}, report);
  EXPECT_EQ(pruned.layout.J, 3);
  ASSERT_EQ(report.droppedLobes, std::vector<int>{3});
  EXPECT_FALSE(report.greyLobes.empty());
  EXPECT_LT(pruned.textureBytes(), full.textureBytes());
  for (int level = 0; level < int(pruned.levels.size()); ++level) {
    const double se = referenceSe(pruned, full, level, S);
    EXPECT_LE(se, profile.errorBudgetPercent) << level;
    EXPECT_NEAR(se, report.seVsFullPercent, report.seVsFullPercent + 1e-9);
  }

  // Zero budget: nothing changes beyond exact constants; the model stays the same.
  profile.errorBudgetPercent = 0.0;
  const ExportModel exact = pruneModel(full, profile, RefitTargets{S, {}}, report);
  EXPECT_EQ(exact.layout.J, 4);
  // (Centres are re-normalised before rounding, which can move one by a half ulp.)
  EXPECT_LE(referenceSe(exact, full, 0, S), 1e-6);

  // A density that needs a mip past the pyramid (3 mips: 4, 2, 1).
  profile.maxTexelDensity = 0.1;
  try {
    pruneModel(full, profile, RefitTargets{S, {}}, report);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("scene.json: max_texel_density:", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace lobe::exports

namespace lobe::exports {
namespace {

// shaders/ of this source tree (the CLI reads the build's embedded copy instead).
std::string sourceShader(std::string_view path) {
  const auto p = std::filesystem::path(__FILE__).parent_path() / "../../shaders" / path;
  std::ifstream in(p);
  if (!in) throw WorkError(p.string() + ": missing");
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(ExportImport, LevelsOffTheMipChainAreFilesPerMipAndReadBackAsWritten) {
  // 6 x 6 -> 3 x 3 -> 2 x 2 -> 1: the pyramid rounds 3 up to 2, GL's chain down to
  // 1, so only 6 and 3 are mips, and the chain does not reach 1 x 1.
  const ParameterLayout L{2, 3};
  std::mt19937 rng(4);
  Project p;
  p.input = "none";
  p.settings.lobes = L.J;
  p.settings.variates = L.Np;
  p.width = p.height = 6;
  auto level = [&](int s) {
    std::vector<double> v;
    for (int t = 0; t < s * s; ++t) {
      const std::vector<double> x = randomTexel(L, rng);
      v.insert(v.end(), x.begin(), x.end());
    }
    return v;
  };
  p.params = level(6);
  for (int s : {1, 2, 3}) p.levels.push_back({s, s, level(s)});
  const auto dir = std::filesystem::temp_directory_path() / "lobe-export-core-perMip";
  std::filesystem::remove_all(dir);
  ExportOptions o;
  o.outputDir = dir.string();
  o.input = "none";
  o.shaderSource = sourceShader;
  const ExportReport r = exportProject(p, o);
  EXPECT_EQ(r.json["mips_after"], 2);
  EXPECT_TRUE(std::filesystem::exists(dir / "textures/centres_mip1.exr"));
  const ImportedExport in = importExport(dir.string());
  const std::vector<ExportLevel> expected = projectMips(p);
  ASSERT_EQ(in.levels.size(), 2u);
  for (std::size_t m = 0; m < 2; ++m) {
    ASSERT_EQ(in.levels[m].params.size(), expected[m].params.size());
    for (std::size_t i = 0; i < expected[m].params.size(); ++i)
      ASSERT_EQ(in.levels[m].params[i], expected[m].params[i]) << m << " " << i;  // half both
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace lobe::exports
