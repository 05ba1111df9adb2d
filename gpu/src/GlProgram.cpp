#include "GlProgram.h"

#include <algorithm>
#include <cstring>

#include "lobe/gpu/GlContext.h"

namespace lobe::gpu {

namespace {

Defines withModel(const Defines& defines) {
  Defines all = ShaderLibrary::modelDefines();
  all.insert(all.end(), defines.begin(), defines.end());
  return all;
}

std::string shaderLog(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::string log(std::max(length, 1), '\0');
  glGetShaderInfoLog(shader, length, nullptr, log.data());
  log.resize(std::strlen(log.c_str()));
  return log;
}

std::string programLog(GLuint program) {
  GLint length = 0;
  glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
  std::string log(std::max(length, 1), '\0');
  glGetProgramInfoLog(program, length, nullptr, log.data());
  log.resize(std::strlen(log.c_str()));
  return log;
}

std::string firstLine(const std::string& s) {
  std::string t = s.substr(0, s.find('\n'));
  while (!t.empty() && (t.back() == '\r' || t.back() == ' ')) t.pop_back();
  return t;
}

GLuint compileStage(GLenum stage, const std::string& path, const Defines& defines,
                    const ShaderLibrary& library) {
  const ResolvedShader src = library.resolve(path, withModel(defines));
  const GLuint shader = glCreateShader(stage);
  const char* text = src.text.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    const std::string log = src.annotateLog(shaderLog(shader));
    glDeleteShader(shader);
    // The first message names the file and line; the rest go to the debug log.
    throw GpuError("shaders/" + path + " does not compile: " + firstLine(log));
  }
  return shader;
}

GLuint link(const std::vector<GLuint>& shaders, const std::string& what) {
  const GLuint program = glCreateProgram();
  for (GLuint s : shaders) glAttachShader(program, s);
  glLinkProgram(program);
  for (GLuint s : shaders) {
    glDetachShader(program, s);
    glDeleteShader(s);
  }
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    const std::string log = programLog(program);
    glDeleteProgram(program);
    throw GpuError(what + " does not link: " + firstLine(log));
  }
  return program;
}

}  // namespace

GlProgram::~GlProgram() {
  if (id_) glDeleteProgram(id_);
}

GlProgram& GlProgram::operator=(GlProgram&& o) noexcept {
  if (this != &o) {
    if (id_) glDeleteProgram(id_);
    id_ = std::exchange(o.id_, 0);
  }
  return *this;
}

GlProgram GlProgram::compute(const std::string& path, const Defines& defines,
                             const ShaderLibrary& library) {
  return GlProgram(
      link({compileStage(GL_COMPUTE_SHADER, path, defines, library)}, "shaders/" + path));
}

GlProgram GlProgram::graphics(const std::string& vertexPath, const std::string& fragmentPath,
                              const Defines& defines, const ShaderLibrary& library) {
  const GLuint vs = compileStage(GL_VERTEX_SHADER, vertexPath, defines, library);
  GLuint fs = 0;
  try {
    fs = compileStage(GL_FRAGMENT_SHADER, fragmentPath, defines, library);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  return GlProgram(link({vs, fs}, "shaders/" + vertexPath + " + " + fragmentPath));
}

Defines layoutDefines(int J, int Np) {
  return {{"LOBE_J", std::to_string(J)}, {"LOBE_NP", std::to_string(Np)}};
}

}  // namespace lobe::gpu
