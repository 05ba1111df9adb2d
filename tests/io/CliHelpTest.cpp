// The command line's conventions and its documentation (docs/CLI.md): `lobe CMD
// --help` for every subcommand, unknown options naming the nearest valid one, the
// bash completion generated from the same option table, docs/CLI.md listing every
// option that --help prints, and the output of `lobe sample -o DIR` accepted as
// INPUT in every layout.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "CliRun.h"

namespace fs = std::filesystem;
using lobe::testing::CliTest;
using lobe::testing::slurp;

namespace {

const std::vector<std::string> kCommands = {"sample", "info",   "slice",  "fit",       "eval",
                                            "report", "render", "export", "completion"};

// The options a help text lists: the first word of each line under "options:".
std::set<std::string> helpOptions(const std::string& help) {
  std::set<std::string> names;
  std::istringstream in(help);
  std::string line;
  bool inOptions = false;
  while (std::getline(in, line)) {
    if (line == "options:") {
      inOptions = true;
      continue;
    }
    if (inOptions && line.empty()) break;
    if (inOptions && line.rfind("  -", 0) == 0) names.insert(line.substr(2, line.find(' ', 2) - 2));
  }
  return names;
}

// The options docs/CLI.md lists for `command`: the `-name` in the first column of
// the table under the heading "### lobe COMMAND".
std::set<std::string> documentedOptions(const std::string& doc, const std::string& command) {
  std::set<std::string> names;
  std::istringstream in(doc);
  std::string line;
  bool inSection = false;
  const std::regex firstCell(R"(^\| `(-[-A-Za-z]+)[ `])");
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0) {
      inSection = line == "### lobe " + command;
      continue;
    }
    std::smatch m;
    if (inSection && std::regex_search(line, m, firstCell)) names.insert(m[1]);
  }
  return names;
}

std::string join(const std::set<std::string>& s) {
  std::string r;
  for (const std::string& x : s) r += x + " ";
  return r;
}

}  // namespace

using CliHelp = CliTest;

TEST_F(CliHelp, EveryCommandPrintsItsUsageAndExitsZero) {
  for (const std::string& command : kCommands) {
    for (const std::string& flag : {"--help", "-h"}) {
      const auto r = lobe(command + " " + flag);
      EXPECT_EQ(r.code, 0) << command << " " << flag << ": " << r.err;
      EXPECT_EQ(r.out.rfind("usage: lobe " + command + " ", 0), 0u) << r.out;
      EXPECT_TRUE(r.err.empty()) << r.err;
      EXPECT_TRUE(helpOptions(r.out).count("--help")) << r.out;
    }
  }
  // --help wins over anything else on the line, bad options included.
  const auto r = lobe("fit @default --lobes zero --help");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("--fine-iterations N"), std::string::npos) << r.out;
  // The overview names every command; without one it is a usage error.
  const auto all = lobe("--help");
  EXPECT_EQ(all.code, 0);
  for (const std::string& command : kCommands)
    EXPECT_NE(all.out.find("  " + command + " "), std::string::npos) << command;
  EXPECT_EQ(lobe("").code, 2);
}

TEST_F(CliHelp, UnknownOptionsNameTheNearestValidOne) {
  const auto r = lobe("fit @default -o " + path("p.lobe") + " --lobe 4");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "lobe: unknown option --lobe (did you mean --lobes?)\n");
  const auto render = lobe("render p.lobe -o x.png --lihgt 0,0 --view 0,0");
  EXPECT_EQ(render.code, 2);
  EXPECT_EQ(render.err, "lobe: render: unknown option --lihgt (did you mean --light?)\n");
  // Far from every option: no guess.
  const auto far = lobe("info @default --completely-different");
  EXPECT_EQ(far.code, 2);
  EXPECT_EQ(far.err, "lobe: unknown option --completely-different\n");
  EXPECT_FALSE(fs::exists(path("p.lobe")));
}

TEST_F(CliHelp, DocsCliListsEveryOptionThatHelpPrints) {
  const std::string doc = slurp(fs::path(LOBE_SOURCE_DIR) / "docs" / "CLI.md");
  ASSERT_FALSE(doc.empty());
  for (const std::string& command : kCommands) {
    const auto r = lobe(command + " --help");
    ASSERT_EQ(r.code, 0) << command;
    std::set<std::string> printed = helpOptions(r.out);
    printed.erase("--help");
    EXPECT_EQ(join(documentedOptions(doc, command)), join(printed))
        << "docs/CLI.md, ### lobe " << command;
  }
}

TEST_F(CliHelp, BashCompletionOffersTheOptionsOfTheTable) {
  const auto r = lobe("completion bash");
  ASSERT_EQ(r.code, 0) << r.err;
  std::ofstream(path("lobe.bash")) << r.out;
  // Completing words through the script itself, as bash does on <Tab>.
  const auto complete = [&](const std::string& words, int cword) {
    const std::string script = path("complete.sh");
    std::ofstream(script) << "source " << path("lobe.bash") << "\nCOMP_WORDS=(" << words
                          << ")\nCOMP_CWORD=" << cword
                          << "\n_lobe\nprintf '%s\\n' \"${COMPREPLY[@]}\"\n";
    const std::string out = path("complete.out");
    EXPECT_EQ(std::system(("bash " + script + " > " + out + " 2>&1").c_str()), 0);
    return slurp(out);
  };
  EXPECT_EQ(complete("lobe fi", 1), "fit\n");
  EXPECT_EQ(complete("lobe fit @default --fine-i", 3), "--fine-iterations\n");
  EXPECT_EQ(complete("lobe fit @default --backend ''", 4), "cpu\ngl\nauto\n");
  EXPECT_EQ(complete("lobe export p.lobe --preset g", 4), "gltf\ngodot\n");
  EXPECT_EQ(complete("lobe sample --layout n", 3), "native\n");
  EXPECT_EQ(lobe("completion zsh").code, 2);
}

TEST_F(CliHelp, SampleOutputIsAnInputInEveryLayout) {
  for (const std::string layout : {"native", "btf", "ubo2003", "utia", "atrium"}) {
    const std::string dir = path("sample-" + layout);
    const auto s = lobe("sample --size 4 --layout " + layout + " -o " + dir);
    ASSERT_EQ(s.code, 0) << layout << ": " << s.err;
    const auto info = lobe("info " + dir + " --json");
    EXPECT_EQ(info.code, 0) << layout << ": " << info.err;
    EXPECT_NE(info.out.find("\"width\": 4"), std::string::npos) << info.out;
    const std::string project = path(layout + ".lobe");
    const auto fit = lobe("fit " + dir + " -o " + project + " --lobes 2 --variates 2");
    EXPECT_EQ(fit.code, 0) << layout << ": " << fit.err;
    EXPECT_TRUE(fs::exists(project)) << layout;
  }
}
