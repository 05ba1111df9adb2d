// `lobe fit/eval --backend cpu|gl|auto` (docs/CLI.md): gl without an OpenGL 4.3 context
// is a usage error (exit 2, one line); auto falls back to cpu with one warning; and a
// GL fit reaches the CPU fit's SE ratio. LOBE_GL_DISABLE=1 makes GL unavailable
// (GlContext::createHeadless honours it), so both paths run on any machine.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "CliRun.h"

namespace {

namespace fs = std::filesystem;

using lobe::testing::CliResult;

int lineCount(const std::string& s) {
  return int(std::count(s.begin(), s.end(), '\n'));
}

class CliGpuBackend : public lobe::testing::CliTest {
 protected:
  nlohmann::json report(const std::string& name) const {
    std::ifstream in(path(name));
    return nlohmann::json::parse(in);
  }
};

// A quick fit of 2 x 2 texels, for the paths that only need to start.
const std::string kSmallFit = "@default:2 --lobes 2 --passes 1 --joint-iterations 10";

TEST_F(CliGpuBackend, GlWithoutOpenGlIsAUsageError) {
  const CliResult r = lobe(
      "fit " + kSmallFit + " -o " + path("p.lobe") + " --backend gl --report " + path("r.json"),
      "LOBE_GL_DISABLE=1");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(r.err,
            "lobe: fit: --backend gl: OpenGL 4.3 core is not available (disabled by "
            "LOBE_GL_DISABLE)\n");
  EXPECT_FALSE(fs::exists(path("p.lobe")));
  EXPECT_FALSE(fs::exists(path("r.json")));
}

TEST_F(CliGpuBackend, AutoWithoutOpenGlFallsBackToCpuWithOneWarning) {
  const CliResult r = lobe(
      "fit " + kSmallFit + " -o " + path("p.lobe") + " --backend auto --report " + path("r.json"),
      "LOBE_GL_DISABLE=1");
  ASSERT_EQ(r.code, 0) << r.err;
  int warnings = 0;
  std::size_t at = 0;
  for (std::size_t nl; (nl = r.err.find('\n', at)) != std::string::npos; at = nl + 1) {
    const std::string line = r.err.substr(at, nl - at);
    if (line.find("--backend auto") == std::string::npos) continue;
    ++warnings;
    EXPECT_NE(line.find("warning"), std::string::npos) << line;
    EXPECT_NE(line.find("OpenGL 4.3 core is not available (disabled by LOBE_GL_DISABLE)"),
              std::string::npos)
        << line;
    EXPECT_NE(line.find("using the cpu backend"), std::string::npos) << line;
  }
  EXPECT_EQ(warnings, 1) << r.err;
  const nlohmann::json j = report("r.json");
  EXPECT_EQ(j.value("backend", ""), "cpu");
  EXPECT_FALSE(j.contains("gl_renderer"));
}

TEST_F(CliGpuBackend, UnknownBackendIsAUsageError) {
  const CliResult r = lobe("fit " + kSmallFit + " -o " + path("p.lobe") + " --backend vulkan");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--backend must be cpu, gl or auto, got 'vulkan'"), std::string::npos)
      << r.err;
}

TEST_F(CliGpuBackend, EvalGlWithoutOpenGlIsAUsageError) {
  ASSERT_EQ(lobe("fit " + kSmallFit + " -o " + path("p.lobe")).code, 0);
  const CliResult r = lobe("eval " + path("p.lobe") + " --backend gl --json", "LOBE_GL_DISABLE=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err,
            "lobe: eval: --backend gl: OpenGL 4.3 core is not available (disabled by "
            "LOBE_GL_DISABLE)\n");
}

// The same fit of the 16 x 16 default sample with each backend. The texels are fitted
// independently (--no-hierarchy): the fit is nonconvex, so float rounding alone moves
// a texel into another local minimum now and then (the CPU's float and double kernels
// differ by a few % on a single texel), and through the hierarchy one texel's minimum
// seeds all the texels below it; 256 independent texels average that out. J = 4 and
// 40 joint iterations keep it to seconds. 2 % of the SE ratio allows the rounding; a
// wrong gradient would stop the solver early or mislead it on every texel.
TEST_F(CliGpuBackend, GlFitReachesTheCpuSeRatio) {
  const std::string fit =
      "fit @default:16 --no-hierarchy --lobes 4 --joint-iterations 40 "
      "--lm-iterations 0 ";
  const CliResult cpu =
      lobe(fit + "-o " + path("cpu.lobe") + " --backend cpu --report " + path("cpu.json"));
  ASSERT_EQ(cpu.code, 0) << cpu.err;
  const CliResult gl =
      lobe(fit + "-o " + path("gl.lobe") + " --backend gl --report " + path("gl.json"));
  ASSERT_EQ(gl.code, 0) << gl.err;
  const nlohmann::json jc = report("cpu.json"), jg = report("gl.json");
  EXPECT_EQ(jc.value("backend", ""), "cpu");
  EXPECT_FALSE(jc.contains("gl_renderer"));
  EXPECT_EQ(jg.value("backend", ""), "gl");
  EXPECT_FALSE(jg.value("gl_renderer", "").empty());
  const double seCpu = jc["se_ratio_percent"].get<double>();
  const double seGl = jg["se_ratio_percent"].get<double>();
  EXPECT_GT(seCpu, 0.0);
  EXPECT_LE(std::abs(seGl - seCpu), 0.02 * seCpu) << "gl " << seGl << " %, cpu " << seCpu << " %";

  // eval's error passes on either backend: the same sums to float rounding
  // (one E_err per texel, each exact to about 1e-6 relative).
  const CliResult ec = lobe("eval " + path("gl.lobe") + " --json --backend cpu");
  const CliResult eg = lobe("eval " + path("gl.lobe") + " --json --backend gl");
  ASSERT_EQ(ec.code, 0) << ec.err;
  ASSERT_EQ(eg.code, 0) << eg.err;
  const double evalCpu = nlohmann::json::parse(ec.out)["se_ratio_percent"].get<double>();
  const double evalGl = nlohmann::json::parse(eg.out)["se_ratio_percent"].get<double>();
  EXPECT_NEAR(evalGl, evalCpu, 1e-5 * evalCpu);
}

}  // namespace
