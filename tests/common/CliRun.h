#pragma once
// Runs the `lobe` binary of this build (LOBE_CLI_PATH) the way a script does, in a
// fixture that gives each test its own folder and texel-store cache.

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

class CliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("lobe-cli-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_ / "cache");
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  // `lobe ARGS` with stdout and stderr captured; `env` is prepended (VAR=value ...).
  CliResult lobe(const std::string& args, const std::string& env = "") const {
    const std::string out = path("stdout"), err = path("stderr");
    const std::string cmd = "LOBE_CACHE_DIR=" + path("cache") + " " + env + " " + LOBE_CLI_PATH +
                            " " + args + " >" + out + " 2>" + err;
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(out), slurp(err)};
  }

  std::filesystem::path dir_;
};

}  // namespace lobe::testing
