#include "lobe/gpu/ShaderLibrary.h"

#include <cstdio>
#include <regex>
#include <set>
#include <sstream>

#include "lobe/gpu/GlContext.h"
#include "lobe/model/ModelConstants.h"

namespace lobe::gpu {

namespace {

// Each file's lines are numbered from number * kLineBase, and its source-string
// number is set too: Mesa 22 reports some errors with source string 0 whatever
// the #line said, but it keeps the line number, so the file is decoded from that.
constexpr int kLineBase = 100000;

std::string lineDirective(int line, int number) {
  return "#line " + std::to_string(number * kLineBase + line) + " " + std::to_string(number) + "\n";
}

std::string directoryOf(std::string_view path) {
  const auto slash = path.rfind('/');
  return slash == std::string_view::npos ? std::string() : std::string(path.substr(0, slash + 1));
}

// Lexically normalised "a/b/../c" -> "a/c".
std::string normalise(const std::string& path) {
  std::vector<std::string> parts;
  std::stringstream in(path);
  for (std::string part; std::getline(in, part, '/');) {
    if (part.empty() || part == ".") continue;
    if (part == ".." && !parts.empty())
      parts.pop_back();
    else
      parts.push_back(part);
  }
  std::string out;
  for (const auto& p : parts) out += (out.empty() ? "" : "/") + p;
  return out;
}

// `#include "name"` with optional spaces; anything else starting with #include is
// an error, so a typo cannot silently drop a file.
bool parseInclude(const std::string& line, std::string& name, bool& malformed) {
  static const std::regex include(R"(^\s*#\s*include\b\s*(.*)$)");
  static const std::regex quoted(R"re(^"([^"]+)"\s*(//.*)?$)re");
  std::smatch m;
  if (!std::regex_match(line, m, include)) return false;
  const std::string rest = m[1];
  std::smatch q;
  malformed = !std::regex_match(rest, q, quoted);
  if (!malformed) name = q[1];
  return true;
}

struct Resolver {
  const ShaderLibrary& library;
  ResolvedShader& out;
  std::set<std::string> included;
  std::vector<std::string> stack;

  void append(const std::string& path) {
    const int number = int(out.files.size());
    out.files.push_back("shaders/" + path);
    stack.push_back(path);
    included.insert(path);
    out.text += lineDirective(1, number);
    std::istringstream in{std::string(library.text(path))};
    int lineNumber = 0;
    for (std::string line; std::getline(in, line);) {
      ++lineNumber;
      std::string name;
      bool malformed = false;
      if (!parseInclude(line, name, malformed)) {
        out.text += line + "\n";
        continue;
      }
      const std::string where = "shaders/" + path + ":" + std::to_string(lineNumber);
      if (malformed) throw GpuError(where + ": #include needs a quoted file name");
      std::string target = normalise(directoryOf(path) + name);
      if (!library.contains(target)) target = normalise(name);
      if (!library.contains(target))
        throw GpuError(where + ": #include \"" + name + "\": no such file in shaders/");
      for (const auto& s : stack)
        if (s == target) throw GpuError(where + ": #include \"" + name + "\" is a cycle");
      if (!included.count(target)) append(target);
      // Back in this file: the next line is lineNumber + 1 of source string `number`.
      out.text += lineDirective(lineNumber + 1, number);
    }
    stack.pop_back();
  }
};

}  // namespace

std::string ResolvedShader::annotateLog(const std::string& log) const {
  // Mesa: "3:12(5): error: ...", NVIDIA: "3(12) : error C1008: ...".
  static const std::regex location(R"((^|\n)(\d+)(?::(\d+)\((\d+)\)|\((\d+)\)))");
  std::string result;
  auto begin = log.cbegin();
  std::smatch m;
  while (std::regex_search(begin, log.cend(), m, location)) {
    result.append(begin, m[0].first);
    int number = std::stoi(m[2]);
    long line = std::stol(m[3].matched ? m[3].str() : m[5].str());
    if (line >= kLineBase) {
      number = int(line / kLineBase);
      line %= kLineBase;
    }
    const std::string file = number >= 0 && number < int(files.size()) ? files[number] : m[2].str();
    result += m[1].str();
    result += file;
    result += ':';
    result += std::to_string(line);
    if (m[3].matched) {
      result += '(';
      result += m[4].str();
      result += ')';
    }
    begin = m[0].second;
  }
  result.append(begin, log.cend());
  return result;
}

const ShaderLibrary& ShaderLibrary::embedded() {
  static const ShaderLibrary library(embedded::files());
  return library;
}

ShaderLibrary::ShaderLibrary(std::vector<ShaderFile> files) {
  for (const auto& f : files) files_.emplace(std::string(f.path), f.text);
}

bool ShaderLibrary::contains(std::string_view path) const {
  return files_.find(path) != files_.end();
}

std::string_view ShaderLibrary::text(std::string_view path) const {
  const auto it = files_.find(path);
  if (it == files_.end()) throw GpuError("shaders/" + std::string(path) + ": no such shader");
  return it->second;
}

ResolvedShader ShaderLibrary::resolve(
    std::string_view path, const std::vector<std::pair<std::string, std::string>>& defines,
    std::string_view version) const {
  ResolvedShader out;
  out.files.push_back("<defines>");
  out.text = "#version " + std::string(version) + "\n";
  for (const auto& [name, value] : defines) out.text += "#define " + name + " " + value + "\n";
  Resolver r{*this, out, {}, {}};
  r.append(normalise(std::string(path)));
  return out;
}

std::vector<std::pair<std::string, std::string>> ShaderLibrary::modelDefines() {
  return model::shaderDefines();
}

}  // namespace lobe::gpu
