// `lobe fit --editable` (docs/FITTING.md, "Editable fits"): every stored lobe of
// every level is physical and readable (mu >= 0, bandwidths at or above the
// floor, centres on the upper hemisphere of their variate), the lobes are in
// the order of their mean energy, and the project says it is editable.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "CliRun.h"
#include "lobe/fit/FitSettings.h"
#include "lobe/fit/LobeCorrespondence.h"
#include "lobe/project/Project.h"

namespace lobe {
namespace {

using lobe::testing::CliResult;

class CliEditable : public lobe::testing::CliTest {};

// Counts the lobes of `params` (texel-major) that break a constraint.
int violations(const ParameterLayout& L, const std::vector<double>& params) {
  int bad = 0;
  for (std::size_t t = 0; t + std::size_t(L.size()) <= params.size(); t += std::size_t(L.size())) {
    const double* x = params.data() + t;
    for (int j = 0; j < L.J; ++j) {
      bool ok = true;
      for (int c = 0; c < 3; ++c) ok = ok && x[L.mu(j, c)] >= 0.0;
      for (int n = 0; n < L.Np; ++n) {
        ok = ok && x[L.lambda(j, n)] >= FitSettings::kEditableLambdaFloor;
        const double* xi = x + L.xi(j, n);
        ok = ok && xi[2] >= 0.0 && std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]) > 0.5;
      }
      bad += !ok;
    }
  }
  return bad;
}

TEST_F(CliEditable, EveryStoredLobeIsPhysicalAndTheLobesAreOrderedByEnergy) {
  for (const std::string input : {"@default:4", "@fabric:4"}) {
    const std::string plain = path("plain.lobe"), editable = path("editable.lobe");
    const CliResult a = lobe("fit " + input + " -o " + plain);
    ASSERT_EQ(a.code, 0) << a.err;
    const CliResult b = lobe("fit " + input + " --editable -o " + editable);
    ASSERT_EQ(b.code, 0) << b.err;
    const Project p = loadProject(plain), e = loadProject(editable);
    const ParameterLayout L = e.settings.layout();
    EXPECT_TRUE(e.settings.editable);
    EXPECT_FALSE(p.settings.editable);
    // The unconstrained fit does break the constraints: the test can fail.
    EXPECT_GT(violations(L, p.params), 0) << input;
    EXPECT_EQ(violations(L, e.params), 0) << input;
    for (const ProjectLevel& level : e.levels) EXPECT_EQ(violations(L, level.params), 0) << input;
    // Lobe j is the j-th largest by mean energy: the order is the identity.
    const std::vector<int> order = energyOrder(L, e.params);
    for (int j = 0; j < L.J; ++j) EXPECT_EQ(order[std::size_t(j)], j) << input;
    std::printf("[ info ] %s: SE ratio %.3f %% unconstrained, %.3f %% editable\n", input.c_str(),
                p.report.value("se_ratio_percent", -1.0), e.report.value("se_ratio_percent", -1.0));
  }
}

}  // namespace
}  // namespace lobe
