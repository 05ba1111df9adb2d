// The repository's own rules, read from its sources: every document that code,
// README or docs cite exists; the core folders include each other without a cycle;
// gpu's public headers and ui reach no GL header.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "CliRun.h"

namespace fs = std::filesystem;
using lobe::testing::slurp;

namespace {

const fs::path kRoot = LOBE_SOURCE_DIR;

std::vector<fs::path> filesUnder(const fs::path& dir, const std::set<std::string>& extensions) {
  std::vector<fs::path> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file() && extensions.count(e.path().extension().string()))
      files.push_back(e.path());
  return files;
}

// The `lobe/FOLDER/...` headers that `file` includes.
std::vector<std::string> lobeIncludes(const fs::path& file) {
  static const std::regex include(R"re(#include "lobe/([a-z]+)/([A-Za-z0-9_]+)\.h")re");
  std::vector<std::string> folders;
  const std::string text = slurp(file);
  for (std::sregex_iterator it(text.begin(), text.end(), include), end; it != end; ++it)
    folders.push_back((*it)[1]);
  return folders;
}

}  // namespace

// Every docs/<name>.md that code, README or docs cite exists, and so does every bare
// <name>.md (in docs/, at the root, or beside the citing file).
TEST(RepositoryDocs, EveryCitedDocumentExists) {
  const fs::path& root = kRoot;
  const std::regex cited(R"((^|[^A-Za-z0-9_/.-])((docs/)?[A-Z][A-Za-z_]*\.md)\b)");
  const std::set<std::string> extensions = {".h",    ".cpp",   ".md",       ".glsl", ".sh",
                                            ".hlsl", ".cmake", ".gdshader", ".txt",  ".json"};
  std::vector<fs::path> files = {root / "README.md", root / "CMakeLists.txt"};
  for (const char* dir : {"app", "core", "gpu", "ui", "shaders", "tests", "bench", "docs",
                          "packaging", "fuzz", "resources", ".ci"}) {
    if (!fs::exists(root / dir)) continue;
    for (const auto& e : fs::recursive_directory_iterator(root / dir))
      if (e.is_regular_file() &&
          (extensions.count(e.path().extension().string()) || e.path().filename() == "run"))
        files.push_back(e.path());
  }
  std::size_t citations = 0;
  for (const fs::path& file : files) {
    const std::string text = slurp(file);
    for (std::sregex_iterator it(text.begin(), text.end(), cited), end; it != end; ++it) {
      const std::string name = (*it)[2];
      ++citations;
      const bool found = name.rfind("docs/", 0) == 0
                             ? fs::exists(root / name)
                             : fs::exists(root / "docs" / name) || fs::exists(root / name) ||
                                   fs::exists(file.parent_path() / name);
      EXPECT_TRUE(found) << fs::relative(file, root).string() << " cites " << name
                         << ", which is not in the repository";
    }
  }
  EXPECT_GT(citations, 50u);
}

// Folder A depends on folder B when a file of core/src/A or core/include/lobe/A
// includes lobe/B/...; the graph of the core folders has no cycle (a depth-first
// search finds no back edge).
TEST(RepositoryLayers, CoreFoldersIncludeEachOtherWithoutACycle) {
  std::map<std::string, std::set<std::string>> uses;
  for (const auto& e : fs::directory_iterator(kRoot / "core" / "src")) {
    const std::string folder = e.path().filename().string();
    for (const fs::path& base :
         {kRoot / "core" / "src" / folder, kRoot / "core" / "include" / "lobe" / folder})
      for (const fs::path& file : filesUnder(base, {".h", ".cpp"}))
        for (const std::string& used : lobeIncludes(file))
          if (used != folder) uses[folder].insert(used);
  }
  ASSERT_GE(uses.size(), 8u);
  std::map<std::string, int> state;  // 1: on the path, 2: done
  std::vector<std::string> path;
  std::string cycle;
  std::function<void(const std::string&)> visit = [&](const std::string& f) {
    state[f] = 1;
    path.push_back(f);
    for (const std::string& g : uses[f]) {
      if (!cycle.empty()) break;
      if (state[g] == 1) {
        for (auto it = std::find(path.begin(), path.end(), g); it != path.end(); ++it)
          cycle += *it + " -> ";
        cycle += g;
      } else if (state[g] == 0) {
        visit(g);
      }
    }
    path.pop_back();
    state[f] = 2;
  };
  for (const auto& [folder, _] : uses)
    if (state[folder] == 0) visit(folder);
  EXPECT_TRUE(cycle.empty()) << "include cycle between core folders: " << cycle;
}

// gpu's public interface carries no GL: no header reachable from gpu/include
// (following its "lobe/..." includes) includes epoxy, GL or EGL. And ui/ makes no
// GL call and includes no header of gpu/src.
TEST(RepositoryLayers, GpuPublicHeadersAndUiReachNoGl) {
  static const std::regex lobeInclude(R"re(#include "(lobe/[A-Za-z0-9_/]+\.h)")re");
  static const std::regex glInclude(R"re(#include\s*[<"](epoxy/|GL/|EGL/))re");
  std::vector<fs::path> pending = filesUnder(kRoot / "gpu" / "include", {".h"});
  ASSERT_GE(pending.size(), 10u);
  std::set<fs::path> seen;
  while (!pending.empty()) {
    const fs::path file = pending.back();
    pending.pop_back();
    if (!seen.insert(file).second) continue;
    const std::string text = slurp(file);
    EXPECT_FALSE(std::regex_search(text, glInclude))
        << fs::relative(file, kRoot).string() << " includes a GL header";
    for (std::sregex_iterator it(text.begin(), text.end(), lobeInclude), end; it != end; ++it)
      for (const char* layer : {"core", "gpu"})
        if (fs::exists(kRoot / layer / "include" / (*it)[1].str()))
          pending.push_back(kRoot / layer / "include" / (*it)[1].str());
  }
  EXPECT_TRUE(seen.count(kRoot / "gpu" / "include" / "lobe" / "gpu" / "MaterialRenderer.h"));

  std::set<std::string> implementationHeaders;
  for (const fs::path& h : filesUnder(kRoot / "gpu" / "src", {".h"}))
    implementationHeaders.insert(h.filename().string());
  // A GL entry point called as a statement or an argument: "glFoo(" after the start
  // of a line, an operator or `return`; not a method such as view->glRenderer() or
  // a declaration such as "QString glProblem() const".
  static const std::regex glCall(R"((^|[\n;{}(,=!&|?:]|\breturn)\s*gl[A-Z]\w*\s*\()");
  static const std::regex quotedInclude(R"re(#include "([A-Za-z0-9_/.]+)")re");
  for (const fs::path& file : filesUnder(kRoot / "ui", {".h", ".cpp"})) {
    const std::string text = slurp(file);
    std::smatch m;
    EXPECT_FALSE(std::regex_search(text, m, glCall))
        << fs::relative(file, kRoot).string() << " calls GL: " << m.str();
    for (std::sregex_iterator it(text.begin(), text.end(), quotedInclude), end; it != end; ++it) {
      const std::string name = fs::path((*it)[1].str()).filename().string();
      const bool own = fs::exists(file.parent_path() / (*it)[1].str());
      EXPECT_FALSE(implementationHeaders.count(name) && !own)
          << fs::relative(file, kRoot).string() << " includes gpu/src/" << name;
    }
  }
}
