// Peak memory of a real `lobe info` run (which builds the texel-major store) on an
// input larger than its memory budget. The child's anonymous resident memory
// (RssAnon of /proc/PID/status: heap and buffers, not the page cache of the
// memory-mapped store, which the kernel can drop at will) is sampled every few
// milliseconds while it runs, and its peak compared with the budget.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "CliRun.h"

extern char** environ;

namespace {

using lobe::testing::CliResult;

// RssAnon of a running process in MiB, or -1 once it is gone.
double anonMiB(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("RssAnon:", 0) == 0) return std::stod(line.substr(8)) / 1024.0;  // kB
  return -1.0;
}

struct PeakRun {
  int code = -1;
  double peakAnonMiB = 0.0;
};

// Runs `lobe args...` with the extra environment and samples its RssAnon until it exits.
PeakRun runSampled(const std::vector<std::string>& args, const std::vector<std::string>& env) {
  std::vector<std::string> envs;
  for (char** e = environ; *e; ++e) envs.emplace_back(*e);
  envs.insert(envs.end(), env.begin(), env.end());
  std::vector<char*> envp, argv;
  for (auto& e : envs) envp.push_back(e.data());
  envp.push_back(nullptr);
  std::string exe = LOBE_CLI_PATH;
  argv.push_back(exe.data());
  std::vector<std::string> a = args;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  PeakRun r;
  if (posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), envp.data()) != 0) return r;
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  while (waitpid(pid, &status, WNOHANG) == 0) {
    r.peakAnonMiB = std::max(r.peakAnonMiB, anonMiB(pid));
    std::this_thread::sleep_for(std::chrono::milliseconds(3));
  }
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class MemoryBudget : public lobe::testing::CliTest {};

TEST_F(MemoryBudget, StoreBuildStaysWithinItsBudget) {
  // A 64 x 64 texel UBO2014 .btf (DFMF, 81 x 81 pairs, 8 components): its texel-major half store
  // is 64^2 x 6561 x 3 x 2 bytes = 161 MiB, decoded in bands of texel rows.
  const std::string btf = path("large.btf");
  const CliResult made =
      lobe("sample -o " + path("large") + " --layout btf --size 64 --components 8");
  ASSERT_EQ(made.code, 0) << made.err;
  ASSERT_TRUE(std::filesystem::exists(path("large/btf.btf"))) << "sample wrote no .btf";
  const std::string input = path("large/btf.btf");
  const std::string cache = "LOBE_CACHE_DIR=" + path("cache");

  // The process's own footprint: the same command on a 2 x 2 input.
  const CliResult tiny = lobe("sample -o " + path("tiny") + " --layout btf --size 2");
  ASSERT_EQ(tiny.code, 0) << tiny.err;
  const PeakRun base = runSampled({"info", path("tiny/btf.btf")}, {cache});
  ASSERT_EQ(base.code, 0);

  const double budgetMiB = 16.0;
  const PeakRun bounded =
      runSampled({"info", input}, {cache, "LOBE_MEMORY_BUDGET_MB=" + std::to_string(budgetMiB)});
  ASSERT_EQ(bounded.code, 0);
  std::printf("peak RssAnon: %.1f MiB for 2x2, %.1f MiB for 64x64 under a %.0f MiB budget\n",
              base.peakAnonMiB, bounded.peakAnonMiB, budgetMiB);
  // The buffers the budget bounds, plus 16 MiB for per-thread scratch and the
  // decoder's factor matrices (the store itself is 161 MiB).
  EXPECT_LT(bounded.peakAnonMiB - base.peakAnonMiB, budgetMiB + 16.0);

  // The measurement can see a breach: the cache is gone, so a rebuild under a
  // generous budget buffers far more of the input at once.
  std::filesystem::remove_all(path("cache"));
  const PeakRun generous = runSampled({"info", input}, {cache, "LOBE_MEMORY_BUDGET_MB=1024"});
  ASSERT_EQ(generous.code, 0);
  std::printf("peak RssAnon: %.1f MiB under a 1024 MiB budget\n", generous.peakAnonMiB);
  EXPECT_GT(generous.peakAnonMiB, bounded.peakAnonMiB + 2.0 * budgetMiB);
}

TEST_F(MemoryBudget, BadBudgetIsOneLineAndExitTwo) {
  ASSERT_EQ(lobe("sample -o " + path("tiny") + " --layout btf --size 2").code, 0);
  const CliResult r = lobe("info " + path("tiny/btf.btf"), "LOBE_MEMORY_BUDGET_MB=lots");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("LOBE_MEMORY_BUDGET_MB: 'lots' is not a size"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace
