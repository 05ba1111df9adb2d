#pragma once
// The shader sources of shaders/, embedded at build time (cmake/EmbedShaders.cmake),
// and the one place where `#include "file"` is resolved: each included file gets a
// `#line` with its own source-string number, so a driver message "3:12(5): error"
// can be rewritten to name shaders/common/srbf.glsl line 12.
//
// Constants shared with C++ (model/ModelConstants.h, workgroup sizes, J and Np of a
// specialised program) are injected as #defines from their C++ definitions, so no
// number is copied by hand between the two languages.

#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace lobe::gpu {

struct ShaderFile {
  std::string_view path;  // relative to shaders/, e.g. "common/srbf.glsl"
  std::string_view text;
};

namespace embedded {
const std::vector<ShaderFile>& files();  // generated
}

// One fully resolved shader: the text handed to glShaderSource, and the file each
// #line source-string number stands for.
struct ResolvedShader {
  std::string text;
  std::vector<std::string> files;  // index = source-string number
  // Rewrites "N:L(C)" / "N(L)" locations of a driver log to "shaders/FILE:L(C)".
  std::string annotateLog(const std::string& log) const;
};

class ShaderLibrary {
 public:
  // The embedded shaders/ tree.
  static const ShaderLibrary& embedded();
  // A library over given files (tests use it for include errors).
  explicit ShaderLibrary(std::vector<ShaderFile> files);

  bool contains(std::string_view path) const;
  std::string_view text(std::string_view path) const;  // throws GpuError if absent

  // `#version 430 core`, then the defines (name -> value, in order), then `path`
  // with every #include resolved (each file once, include guards not needed).
  // Throws GpuError naming the including file and line for a missing file or a cycle.
  ResolvedShader resolve(std::string_view path,
                         const std::vector<std::pair<std::string, std::string>>& defines = {},
                         std::string_view version = "430 core") const;

  // The defines every program gets: the model's numerical guards of
  // model/ModelConstants.h, printed with enough digits to round-trip.
  static std::vector<std::pair<std::string, std::string>> modelDefines();

 private:
  std::map<std::string, std::string_view, std::less<>> files_;
};

}  // namespace lobe::gpu
