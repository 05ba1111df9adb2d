#pragma once
// A linked GL program built from ShaderLibrary sources, with its compile and link
// logs rewritten to name the shaders/ files. Owns the GL name.

#include <epoxy/gl.h>

#include <string>
#include <utility>
#include <vector>

#include "lobe/gpu/ShaderLibrary.h"

namespace lobe::gpu {

using Defines = std::vector<std::pair<std::string, std::string>>;

class GlProgram {
 public:
  GlProgram() = default;
  ~GlProgram();
  GlProgram(GlProgram&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  GlProgram& operator=(GlProgram&& o) noexcept;
  GlProgram(const GlProgram&) = delete;
  GlProgram& operator=(const GlProgram&) = delete;

  // A compute program from one entry point (e.g. "fit/gradient.comp"). The model
  // defines of ShaderLibrary::modelDefines() come first, then `defines`.
  static GlProgram compute(const std::string& path, const Defines& defines = {},
                           const ShaderLibrary& library = ShaderLibrary::embedded());
  // A vertex + fragment program.
  static GlProgram graphics(const std::string& vertexPath, const std::string& fragmentPath,
                            const Defines& defines = {},
                            const ShaderLibrary& library = ShaderLibrary::embedded());

  GLuint id() const { return id_; }
  void use() const { glUseProgram(id_); }
  // -1 if the uniform is absent or optimised away (GL ignores such sets).
  GLint uniform(const char* name) const { return glGetUniformLocation(id_, name); }

 private:
  explicit GlProgram(GLuint id) : id_(id) {}
  GLuint id_ = 0;
};

// The "#define" list for a program specialised to one parameter layout.
Defines layoutDefines(int J, int Np);

}  // namespace lobe::gpu
