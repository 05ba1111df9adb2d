#pragma once
// Runs the `lobe` binary of this build (LOBE_CLI_PATH) the way a script does, in
// fixtures that give each test (CliTest) or each suite (CliSuiteTest) its own folder
// and texel-store cache.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace lobe::testing {

struct CliResult {
  int code = -1;  // the exit status; -1 if the process did not exit normally
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// `lobe ARGS` run with the texel-store cache dir/cache, stdout and stderr captured
// in dir; `env` is prepended (VAR=value ...).
inline CliResult runLobe(const std::filesystem::path& dir, const std::string& args,
                         const std::string& env = "") {
  const std::string out = (dir / "stdout").string(), err = (dir / "stderr").string();
  const std::string cmd = "LOBE_CACHE_DIR=" + (dir / "cache").string() + " " + env + " " +
                          LOBE_CLI_PATH + " " + args + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
}

// An empty folder temp/lobe-cli-PID-NAME with an empty texel-store cache in it.
inline std::filesystem::path makeCliDir(const std::string& name) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("lobe-cli-" + std::to_string(::getpid()) + "-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir / "cache");
  return dir;
}

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* test = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = makeCliDir(std::string(test->test_suite_name()) + "-" + test->name());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // `lobe ARGS` with stdout and stderr captured; `env` is prepended (VAR=value ...).
  CliResult lobe(const std::string& args, const std::string& env = "") const {
    return runLobe(dir_, args, env);
  }

  std::filesystem::path dir_;
};

// CliTest for a suite whose tests share one folder, made before its first test and
// removed after its last, so that the suite's inputs (fits) are made once: a
// SetUpTestSuite of `Suite`, the deriving fixture, calls this one's first.
template <class Suite>
class CliSuiteTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = makeCliDir(::testing::UnitTest::GetInstance()->current_test_suite()->name());
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  static std::string path(const std::string& name) { return (dir_ / name).string(); }

  // `lobe ARGS` with stdout and stderr captured; `env` is prepended (VAR=value ...).
  static CliResult lobe(const std::string& args, const std::string& env = "") {
    return runLobe(dir_, args, env);
  }

  static inline std::filesystem::path dir_;
};

}  // namespace lobe::testing
