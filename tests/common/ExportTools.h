#pragma once
// Runs the external tools the export tests check their products with (compilers,
// validators), found by CMake (tests/CMakeLists.txt). A tool that was not found is a
// failure with its name, never a skip.

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "CliRun.h"

namespace lobe::testing {

struct ToolResult {
  int code = -1;       // the exit status; -1 if it did not exit normally or was not found
  std::string output;  // stdout and stderr together
};

// `program ARGS` with stdout and stderr captured together.
inline ToolResult runTool(const std::string& program, const std::string& args) {
  if (program.empty() || program.find("NOTFOUND") != std::string::npos)
    return {-1, "tool not found at configure time: '" + program +
                    "' (packaging/install-deps.sh installs it)"};
  static std::atomic<int> counter{0};
  const std::filesystem::path log =
      std::filesystem::temp_directory_path() /
      ("lobe-tool-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".log");
  const std::string cmd = program + " " + args + " >" + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  ToolResult r{WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(log)};
  std::filesystem::remove(log);
  return r;
}

}  // namespace lobe::testing
