// `lobe eval --baseline pca|tensor|pca,tensor` (docs/CLI.md): both baselines at the fit's bytes (or
// --bytes), their JSON keys, the text output, and the bad-usage contract (exit 2, one line).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "CliRun.h"
#include "lobe/baseline/TensorBaseline.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/io/BtfSource.h"
#include "lobe/io/Input.h"

namespace {

using lobe::testing::CliResult;
using nlohmann::json;

// One quick fit (4x4 texels, J = 2, one pass: about 3 s) shared by every test of the suite.
class CliBaseline : public lobe::testing::CliSuiteTest<CliBaseline> {
 protected:
  static void SetUpTestSuite() {
    CliSuiteTest::SetUpTestSuite();
    fit_ = lobe("fit @default:4 --lobes 2 --passes 1 -o " + path("fit.lobe"));
  }
  void SetUp() override { ASSERT_EQ(fit_.code, 0) << fit_.err; }

  static json evalJson(const std::string& options) {
    const CliResult r = lobe("eval " + path("fit.lobe") + " --json " + options);
    EXPECT_EQ(r.code, 0) << r.err;
    return r.code == 0 ? json::parse(r.out) : json::object();
  }

  static inline CliResult fit_;
};

TEST_F(CliBaseline, BothBaselinesRunAtTheFitsBytes) {
  const json j = evalJson("--baseline pca,tensor");
  ASSERT_EQ(j.at("baselines").size(), 2u);
  EXPECT_EQ(j.at("baseline"), j["baselines"][0]);  // the first, as before `baselines` existed
  const json& pca = j["baselines"][0];
  const json& tensor = j["baselines"][1];
  EXPECT_EQ(pca.at("method"), "pca");
  EXPECT_EQ(tensor.at("method"), "tensor");
  const std::size_t budget = j.at("bytes_params").get<std::size_t>();
  for (const json& b : {pca, tensor}) {
    EXPECT_EQ(b.at("budget_bytes").get<std::size_t>(), budget);
    EXPECT_GT(b.at("se_ratio_percent").get<double>(), 0.0);
    EXPECT_LE(b.at("se_ratio_percent").get<double>(), 100.0);
    EXPECT_GE(b.at("seconds").get<double>(), 0.0);
    EXPECT_EQ(b.at("fit_seconds"), b.at("seconds"));  // a one-point report for `lobe report`
    EXPECT_TRUE(b.contains("psnr_db"));
  }
  // The Tucker model's bytes, counted here: 2 bytes per factor and core number (81 views and 81
  // lights, 3 channels, 16 texels).
  const json& ranks = tensor.at("ranks");
  const std::size_t Rv = ranks.at("views"), Rl = ranks.at("lights"), Rc = ranks.at("colours"),
                    Rt = ranks.at("texels");
  EXPECT_GE(Rv * Rl * Rc * Rt, 1u);
  const std::size_t bytes = 2 * (81 * Rv + 81 * Rl + 3 * Rc + 16 * Rt + Rv * Rl * Rc * Rt);
  EXPECT_EQ(tensor.at("bytes").get<std::size_t>(), bytes);
  EXPECT_LE(bytes, budget);
  EXPECT_NEAR(tensor.at("compression_ratio").get<double>(),
              j.at("bytes_raw").get<double>() / double(bytes), 1e-9);
}

TEST_F(CliBaseline, TensorAloneMatchesTheLibraryOnTheSameData) {
  const json j = evalJson("--baseline tensor --bytes 6000");
  const json& b = j.at("baseline");
  EXPECT_EQ(b.at("method"), "tensor");
  EXPECT_EQ(b.at("budget_bytes"), 6000);
  EXPECT_LE(b.at("bytes").get<std::size_t>(), 6000u);
  EXPECT_EQ(j.at("baselines").size(), 1u);

  // The same search, run here on the input the project names: the CLI measures that data.
  ::setenv("LOBE_CACHE_DIR", path("cache").c_str(), 1);
  const auto source = lobe::io::openInput("@default:4");
  const lobe::Btf btf = lobe::io::inputStore(*source).load();
  const lobe::baseline::TensorResult direct = lobe::baseline::evaluateTensorForBytes(btf, 6000);
  EXPECT_DOUBLE_EQ(b.at("se_ratio_percent").get<double>(), direct.seRatioPercent);
  EXPECT_EQ(b.at("bytes").get<std::size_t>(), direct.bytes);
  EXPECT_EQ(b.at("ranks").at("texels").get<int>(), direct.ranks.texel);

  // More bytes never cost error.
  const json more = evalJson("--baseline tensor --bytes 60000");
  EXPECT_LE(more["baseline"]["se_ratio_percent"].get<double>(),
            b["se_ratio_percent"].get<double>() + 1e-4);
}

TEST_F(CliBaseline, TextOutputNamesBothBaselines) {
  const CliResult r = lobe("eval " + path("fit.lobe") + " --baseline pca,tensor");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("PCA ("), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Tucker (ranks "), std::string::npos) << r.out;
}

TEST_F(CliBaseline, UnknownBaselineIsBadUsage) {
  for (const std::string list : {"svd", "pca,", "tensor,pca,x"}) {
    const CliResult r = lobe("eval " + path("fit.lobe") + " --baseline " + list);
    EXPECT_EQ(r.code, 2) << list;
    EXPECT_NE(r.err.find("--baseline takes pca, tensor or pca,tensor, got '" + list + "'"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
}

// The targeted-effort and bandwidth settings are checked where they enter.
TEST_F(CliBaseline, BadEffortSettingsExitTwoWithOneLineNamingTheSetting) {
  const std::pair<std::string, std::string> cases[] = {
      {"--polish 1.5", "--polish must be a fraction in [0, 1]"},
      {"--rescue 2", "--rescue must be a fraction in [0, 1]"},
      {"--lambda-max 5000", "--lambda-max must be at most 4096"},
      {"--polish-stride 0", "--polish-stride"},
      {"--polish-iterations 0", "--polish-iterations"}};
  for (const auto& [flags, message] : cases) {
    const CliResult r = lobe("fit @default:4 -o " + path("bad.lobe") + " " + flags);
    EXPECT_EQ(r.code, 2) << flags;
    EXPECT_NE(r.err.find(message), std::string::npos) << flags << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(path("bad.lobe"))) << flags;
  }
}

}  // namespace
