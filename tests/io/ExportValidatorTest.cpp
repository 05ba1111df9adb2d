// Every glTF `lobe export --preset gltf` writes, checked by Khronos' glTF-Validator
// (npm gltf-validator, run with node; packaging/install-test-deps.sh installs it):
// no errors and no warnings, full and scene-profiled.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "CliRun.h"
#include "ExportTools.h"

namespace {

namespace fs = std::filesystem;
using lobe::testing::CliResult;
using lobe::testing::runTool;
using lobe::testing::ToolResult;
using nlohmann::json;

const fs::path kScript = fs::path(LOBE_SOURCE_DIR) / "tests/io/validate_gltf.js";

class ExportValidator : public lobe::testing::CliSuiteTest<ExportValidator> {
 protected:
  static void SetUpTestSuite() {
    CliSuiteTest::SetUpTestSuite();
    setup_ = lobe("fit @default:4 --lobes 2 --passes 1 -o " + path("p.lobe"));
  }
  void SetUp() override { ASSERT_EQ(setup_.code, 0) << setup_.err; }

  // The validator's report on dir/scene.gltf; fails the test when it cannot run.
  static json validate(const std::string& dir) {
    const ToolResult r = runTool(
        LOBE_NODE, kScript.string() + " " + LOBE_GLTF_VALIDATOR_DIR + " " + dir + "/scene.gltf");
    EXPECT_EQ(r.code, 0) << r.output;
    try {
      return json::parse(r.output);
    } catch (const json::exception& e) {
      ADD_FAILURE() << "not a validator report: " << e.what() << "\n" << r.output;
      return json::object();
    }
  }

  static inline CliResult setup_;
};

// The messages of the report's errors and warnings (severity 0 and 1), one a line.
std::string problems(const json& report) {
  std::string s;
  for (const json& m : report["issues"].value("messages", json::array()))
    if (m.value("severity", 9) <= 1)
      s += m.value("code", "?") + " at " + m.value("pointer", "") + ": " + m.value("message", "") +
           "\n";
  return s;
}

TEST_F(ExportValidator, KhronosValidatorFindsNoErrorsAndNoWarnings) {
  std::ofstream(path("scene.json")) << R"({"error_budget_percent": 1.0, "lights": 2})";
  for (const std::string& scene : {std::string(), " --scene " + path("scene.json")}) {
    const std::string dir = path(scene.empty() ? "full" : "profiled");
    SCOPED_TRACE(dir);
    const CliResult r = lobe("export " + path("p.lobe") + " --preset gltf" + scene + " -o " + dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const json report = validate(dir);
    ASSERT_TRUE(report.contains("issues")) << report.dump(2);
    EXPECT_EQ(report["issues"]["numErrors"], 0) << problems(report);
    EXPECT_EQ(report["issues"]["numWarnings"], 0) << problems(report);
    // It read the file as glTF 2.0 and saw the mesh: not an empty pass.
    EXPECT_EQ(report["info"]["version"], "2.0");
    EXPECT_GE(report["info"]["drawCallCount"].get<int>(), 1);
  }
}

// The same run finds what a broken file gets wrong: the check is not an empty pass.
TEST_F(ExportValidator, KhronosValidatorReportsABrokenAccessor) {
  const std::string dir = path("broken");
  const CliResult r = lobe("export " + path("p.lobe") + " --preset gltf -o " + dir);
  ASSERT_EQ(r.code, 0) << r.err;
  json g = json::parse(lobe::testing::slurp(dir + "/scene.gltf"));
  g["accessors"][0]["count"] = 400;  // past the end of its buffer view
  std::ofstream(dir + "/scene.gltf") << g.dump(2);
  const json report = validate(dir);
  EXPECT_GE(report["issues"]["numErrors"].get<int>(), 1) << report.dump(2);
}

}  // namespace
