// End-to-end stability of `lobe fit` / `lobe eval` on extreme inputs, and the
// exit codes of docs/CLI.md for bad usage and unreadable inputs.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "TempDir.h"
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

using CliStability = lobe::testing::TempDirTest<lobe::testing::OwnCache::Yes>;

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
        "fit @nosuchmaterial -o x.lobe", "fit @default:2 -o x.lobe --backend vulkan --lobes 2"}) {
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

namespace {

// `kill -9` in the middle of a fit, then `--resume`: the project equals that
// of an uninterrupted run bit for bit (checkpoints hold the exact state at a
// band boundary, and the fit is deterministic).
TEST_F(CliStability, KilledFitResumesToTheSameProject) {
  const std::string common =
      " --lobes 3 --band-texels 8 --checkpoint-seconds 0 --fine-iterations 10 --joint-iterations 30"
      " --lm-iterations 2";
  ASSERT_EQ(runLobe("fit @default:8 -o " + path("full.lobe") + common).code, 0);
  const lobe::Project full = lobe::loadProject(path("full.lobe"));

  const std::string project = path("killed.lobe"), checkpoint = project + ".checkpoint";
  bool killedMidway = false;
  for (int attempt = 0; attempt < 5 && !killedMidway; ++attempt) {
    fs::remove(checkpoint);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string cmd = std::string("exec ") + LOBE_CLI_PATH + " fit @default:8 -o " +
                              project + common + " >/dev/null 2>&1";
      ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    // Wait for a few checkpoints, then kill without warning.
    int seen = 0;
    auto last = fs::file_time_type::min();
    for (int i = 0; i < 4000 && seen < 3 + attempt; ++i) {
      std::error_code ec;
      const auto t = fs::last_write_time(checkpoint, ec);
      if (!ec && t != last) {
        last = t;
        ++seen;
      }
      ::usleep(2000);
    }
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    killedMidway = WIFSIGNALED(status) && fs::exists(checkpoint);
  }
  ASSERT_TRUE(killedMidway) << "the fit finished before it could be killed";
  EXPECT_FALSE(fs::exists(project)) << "a killed fit must not leave a project";
  const Result r = runLobe("fit @default:8 -o " + project + common + " --resume");
  ASSERT_EQ(r.code, 0) << r.err;
  const lobe::Project resumed = lobe::loadProject(project);
  ASSERT_EQ(resumed.params.size(), full.params.size());
  EXPECT_EQ(resumed.params, full.params);
  ASSERT_EQ(resumed.levels.size(), full.levels.size());
  for (std::size_t i = 0; i < full.levels.size(); ++i)
    EXPECT_EQ(resumed.levels[i].params, full.levels[i].params) << "level " << i;
  EXPECT_FALSE(fs::exists(checkpoint)) << "a finished fit removes its checkpoint";
  // Resuming without a checkpoint is bad usage.
  EXPECT_EQ(runLobe("fit @default:8 -o " + project + common + " --resume").code, 2);
}

// Incremental J: lobes added to an earlier fit, which is never worse on the
// finest level than the fit it started from.
TEST_F(CliStability, AddingLobesToAFitLowersItsError) {
  const std::string common = " --fine-iterations 10 --joint-iterations 30 --lm-iterations 2";
  ASSERT_EQ(runLobe("fit @default:4 -o " + path("j2.lobe") + " --lobes 2" + common).code, 0);
  const Result r = runLobe("fit @default:4 -o " + path("j4.lobe") + " --lobes 4 --from " +
                           path("j2.lobe") + common);
  ASSERT_EQ(r.code, 0) << r.err;
  const lobe::Project j2 = lobe::loadProject(path("j2.lobe"));
  const lobe::Project j4 = lobe::loadProject(path("j4.lobe"));
  EXPECT_EQ(j4.settings.lobes, 4);
  EXPECT_EQ(j4.levels.size(), j2.levels.size());
  EXPECT_LT(j4.report.at("se_ratio_percent").get<double>(),
            j2.report.at("se_ratio_percent").get<double>());
  // More lobes than the earlier fit is required.
  EXPECT_EQ(
      runLobe("fit @default:4 -o " + path("bad.lobe") + " --lobes 2 --from " + path("j4.lobe"))
          .code,
      2);
}

}  // namespace

namespace {

// --time-limit stops with exit 1 and a checkpoint that --resume finishes;
// --target-se stops once the finest level is below the target.
TEST_F(CliStability, TimeLimitAndTargetStopTheFit) {
  const std::string project = path("t.lobe");
  const std::string common = " --lobes 3 --fine-iterations 10 --joint-iterations 30";
  Result r = runLobe("fit @default:8 -o " + project + common + " --time-limit 0.2");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("time limit"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(project + ".checkpoint"));
  r = runLobe("fit @default:8 -o " + project + common + " --resume --report " + path("t.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(project));

  r = runLobe("fit @default:8 -o " + path("g.lobe") + common + " --target-se 60 --report " +
              path("g.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(path("g.json"));
  const auto rep = nlohmann::json::parse(in);
  EXPECT_EQ(rep.at("stopped"), "target-se");
  EXPECT_LE(rep.at("se_ratio_percent").get<double>(), 60.0 * 1.05);
}

// --target-se without --lobes: trial fits choose J, Np and the parameterization
// (fit/ModelSelection.h), J grows on the real fit until the target is met, and a
// target out of reach is said to be so, naming the limits, before any fitting.
TEST_F(CliStability, TargetSeChoosesTheModelOrSaysItCannot) {
  const std::string common = " --fine-iterations 10 --joint-iterations 30";
  Result r = runLobe("fit @default:8 -o " + path("a.lobe") + common +
                     " --target-se 25 --max-lobes 8 --report " + path("a.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(path("a.json"));
  const auto rep = nlohmann::json::parse(in);
  EXPECT_TRUE(rep.at("target_met").get<bool>());
  EXPECT_LE(rep.at("se_ratio_percent").get<double>(), 25.0);
  const auto& sel = rep.at("model_selection");
  EXPECT_TRUE(sel.at("trials_met_target").get<bool>());
  EXPECT_FALSE(sel.at("trials").empty());
  // The project holds what was chosen (or grown to), within the limits.
  const lobe::Project p = lobe::loadProject(path("a.lobe"));
  EXPECT_EQ(p.settings.lobes, rep.at("lobes").get<int>());
  EXPECT_LE(p.settings.lobes, 8);

  r = runLobe("fit @default:8 -o " + path("b.lobe") + common +
              " --target-se 0.001 --max-lobes 2 --max-variates 3 --report " + path("b.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("cannot be met within --max-lobes 2 and --max-variates 3"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(path("b.lobe")));
  std::ifstream bin(path("b.json"));
  const auto b = nlohmann::json::parse(bin);
  EXPECT_FALSE(b.at("target_met").get<bool>());
  EXPECT_LE(b.at("model_selection").at("lobes").get<int>(), 2);
}

}  // namespace
