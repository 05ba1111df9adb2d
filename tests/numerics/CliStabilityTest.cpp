// End-to-end stability of `lobe fit` / `lobe eval` on extreme inputs, and the
// exit codes of CLI.md for bad usage and unreadable inputs.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "lobe/project/Project.h"

namespace {

namespace fs = std::filesystem;

struct Result {
  int code;
  std::string err;
};

Result runLobe(const std::string& args) {
  const fs::path errFile =
      fs::temp_directory_path() / ("lobe-cli-" + std::to_string(::getpid()) + ".err");
  const std::string cmd =
      std::string(LOBE_CLI_PATH) + " " + args + " >/dev/null 2>" + errFile.string();
  const int status = std::system(cmd.c_str());
  std::ifstream in(errFile);
  std::string err((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  fs::remove(errFile);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, err};
}

// Every number anywhere in the JSON is finite.
void expectAllFinite(const nlohmann::json& j, const std::string& where) {
  if (j.is_number_float()) {
    EXPECT_TRUE(std::isfinite(j.get<double>())) << where;
  } else if (j.is_structured()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      expectAllFinite(*it, where + "/" + (j.is_object() ? it.key() : std::string("[]")));
  }
}

class CliStability : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("lobe-cli-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

void fitAndCheck(const std::string& input, const std::string& project, const std::string& report) {
  const Result r = runLobe("fit " + input + " -o " + project + " --lobes 3 --report " + report);
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream rin(report);
  const auto rep = nlohmann::json::parse(rin);
  expectAllFinite(rep, "report");
  for (const char* key : {"se_ratio_percent", "psnr_db", "compression_ratio", "bytes_params",
                          "bytes_raw", "fit_seconds", "lobes", "variates", "parameterization",
                          "levels", "trace", "backend", "threads", "seed", "version"})
    EXPECT_TRUE(rep.contains(key)) << key;
  const lobe::Project proj = lobe::loadProject(project);
  for (double v : proj.params) ASSERT_TRUE(std::isfinite(v));
  for (const auto& level : proj.levels)
    for (double v : level.params) ASSERT_TRUE(std::isfinite(v));
}

TEST_F(CliStability, AllBlackTexelsGiveNoNanOrInf) {
  fitAndCheck("@black:3", path("black.lobe"), path("black.json"));
}

TEST_F(CliStability, DynamicRangeOf1e6GivesNoNanOrInf) {
  fitAndCheck("@hdr:4", path("hdr.lobe"), path("hdr.json"));
}

TEST_F(CliStability, BadFlagsExitWithTwoAndOneLine) {
  for (const std::string args :
       {"fit @default:2 -o x.lobe --lobes 0", "fit @default:2 -o x.lobe --bogus",
        "fit @default:2 -o x.lobe --param sideways", "fit @default:2", "frobnicate",
        "fit @nosuchmaterial -o x.lobe", "fit @default:2 -o x.lobe --backend gl --lobes 2"}) {
    const Result r = runLobe(args);
    EXPECT_EQ(r.code, 2) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << ": " << r.err;
  }
}

TEST_F(CliStability, UnreadableInputsExitWithTwoNamingTheFile) {
  const std::string missing = path("missing.lbtf");
  Result r = runLobe("info " + missing);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(missing), std::string::npos) << r.err;

  const std::string garbage = path("garbage.lbtf");
  std::ofstream(garbage) << "not a btf at all";
  r = runLobe("fit " + garbage + " -o " + path("g.lobe"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(garbage), std::string::npos) << r.err;

  const std::string badProject = path("bad.lobe");
  std::ofstream(badProject) << "{\"format\": \"lobe-project\", \"version\": 1}";
  r = runLobe("eval " + badProject);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(badProject), std::string::npos) << r.err;
}

TEST_F(CliStability, SampleInfoFitEvalRoundTrip) {
  ASSERT_EQ(runLobe("sample -o " + path("s") + " --size 3").code, 0);
  const std::string store = path("s/btf.lbtf");
  ASSERT_TRUE(fs::exists(store));
  ASSERT_EQ(runLobe("fit " + store + " -o " + path("s.lobe") + " --lobes 2").code, 0);
  EXPECT_EQ(runLobe("eval " + path("s.lobe") + " --json --baseline pca").code, 0);
}

}  // namespace
