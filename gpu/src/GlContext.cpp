#include "lobe/gpu/GlContext.h"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "lobe/util/Log.h"

namespace lobe::gpu {

struct GlContext::Egl {
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  std::string platform;
  ~Egl() {
    if (display == EGL_NO_DISPLAY) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    if (context != EGL_NO_CONTEXT) eglDestroyContext(display, context);
    eglTerminate(display);
  }
};

namespace {

bool hasExtension(const char* list, const std::string& name) {
  if (!list) return false;
  const std::string all = std::string(" ") + list + " ";
  return all.find(" " + name + " ") != std::string::npos;
}

// Candidate displays, most headless first: Mesa's surfaceless platform (no
// window system at all), then the EGL devices (what NVIDIA's driver offers on a
// headless GPU machine), then the default display.
std::vector<std::pair<EGLDisplay, std::string>> candidateDisplays() {
  std::vector<std::pair<EGLDisplay, std::string>> out;
  const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (hasExtension(clientExtensions, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay d =
        eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (d != EGL_NO_DISPLAY) out.emplace_back(d, "surfaceless");
  }
  if (hasExtension(clientExtensions, "EGL_EXT_device_enumeration") &&
      hasExtension(clientExtensions, "EGL_EXT_platform_device")) {
    EGLDeviceEXT devices[8];
    EGLint count = 0;
    if (eglQueryDevicesEXT(8, devices, &count))
      for (EGLint i = 0; i < count; ++i) {
        EGLDisplay d = eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        if (d != EGL_NO_DISPLAY) out.emplace_back(d, "device " + std::to_string(i));
      }
  }
  EGLDisplay d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
  if (d != EGL_NO_DISPLAY) out.emplace_back(d, "default");
  return out;
}

void GLAPIENTRY debugMessage(GLenum, GLenum type, GLuint id, GLenum severity, GLsizei,
                             const GLchar* message, const void*) {
  const std::string text = "GL debug (" + std::to_string(id) + "): " + message;
  if (type == GL_DEBUG_TYPE_ERROR || severity == GL_DEBUG_SEVERITY_HIGH)
    log::error(text);
  else if (severity == GL_DEBUG_SEVERITY_MEDIUM)
    log::warning(text);
  else
    log::debug(text);
}

}  // namespace

GlContext::~GlContext() = default;

std::unique_ptr<GlContext> GlContext::createHeadless(bool debug) {
  // LOBE_GL_DISABLE=1 behaves like a machine without GL (tests of the CLI's fallback).
  if (const char* env = std::getenv("LOBE_GL_DISABLE"); env && *env && std::string(env) != "0")
    throw GpuUnavailable("disabled by LOBE_GL_DISABLE");
  if (const char* env = std::getenv("LOBE_GL_DEBUG"); env && *env && std::string(env) != "0")
    debug = true;
  const std::vector<std::pair<EGLDisplay, std::string>> displays = candidateDisplays();
  if (displays.empty())
    throw GpuUnavailable(
        "OpenGL: no EGL display (is Mesa's libEGL installed? Debian: libegl1, "
        "libegl-mesa0, libgl1-mesa-dri)");
  std::string tried;
  for (const auto& [display, platform] : displays) {
    auto egl = std::make_unique<Egl>();
    egl->display = display;
    egl->platform = platform;
    EGLint major = 0, minor = 0;
    if (!eglInitialize(display, &major, &minor)) {
      egl->display = EGL_NO_DISPLAY;
      tried += (tried.empty() ? "" : "; ") + platform + ": eglInitialize failed";
      continue;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
      tried += (tried.empty() ? "" : "; ") + platform + ": no desktop OpenGL API";
      continue;
    }
    // Without EGL_KHR_no_config_context a config is needed only to satisfy the API;
    // nothing is ever drawn to an EGL surface (rendering goes to framebuffer objects).
    EGLConfig config = EGL_NO_CONFIG_KHR;
    if (!hasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_no_config_context")) {
      const EGLint attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
      EGLint n = 0;
      if (!eglChooseConfig(display, attribs, &config, 1, &n) || n < 1) {
        tried += (tried.empty() ? "" : "; ") + platform + ": no OpenGL config";
        continue;
      }
    }
    const EGLint contextAttribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                     4,
                                     EGL_CONTEXT_MINOR_VERSION,
                                     3,
                                     EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                     EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                     EGL_CONTEXT_OPENGL_DEBUG,
                                     debug ? EGL_TRUE : EGL_FALSE,
                                     EGL_NONE};
    egl->context = eglCreateContext(display, config, EGL_NO_CONTEXT, contextAttribs);
    if (egl->context == EGL_NO_CONTEXT) {
      tried += (tried.empty() ? "" : "; ") + platform + ": no OpenGL 4.3 core context";
      continue;
    }
    if (!eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl->context)) {
      tried += (tried.empty() ? "" : "; ") + platform + ": cannot make the context current";
      continue;
    }
    std::unique_ptr<GlContext> ctx(new GlContext);
    ctx->egl_ = std::move(egl);
    ctx->owner_ = std::this_thread::get_id();
    ctx->queryAndInstallDebug(debug);
    log::debug("OpenGL: " + ctx->renderer_ + ", " + ctx->version_ + " (EGL " + platform + ")");
    return ctx;
  }
  throw GpuUnavailable("OpenGL 4.3 core is not available (" + tried + ")");
}

std::unique_ptr<GlContext> GlContext::adoptCurrent() {
  if (!glGetString(GL_VERSION)) throw GpuUnavailable("OpenGL: no context is current to adopt");
  std::unique_ptr<GlContext> ctx(new GlContext);
  ctx->owner_ = std::this_thread::get_id();
  ctx->queryAndInstallDebug(false);
  return ctx;
}

void GlContext::queryAndInstallDebug(bool debug) {
  if (epoxy_gl_version() < 43) {
    const char* v = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    throw GpuUnavailable(std::string("OpenGL 4.3 core is needed, the driver gives ") +
                         (v ? v : "no version"));
  }
  renderer_ = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  version_ = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  glGetIntegerv(GL_MAX_COMPUTE_SHARED_MEMORY_SIZE, &maxComputeShared_);
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &maxArrayLayers_);
  glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxTextureSize_);
  if (debug) {
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    glDebugMessageCallback(debugMessage, nullptr);
  }
}

void GlContext::makeCurrent() {
  if (!isOwner()) throw GpuError("OpenGL: the context is used from a thread that does not own it");
  if (egl_ && !eglMakeCurrent(egl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_->context))
    throw GpuError("OpenGL: eglMakeCurrent failed");
}

void GlContext::checkCurrent() const {
  if (!isOwner()) throw GpuError("OpenGL: the context is used from a thread that does not own it");
  if (egl_ && eglGetCurrentContext() != egl_->context)
    throw GpuError("OpenGL: the context is not current");
}

void checkGlError(const char* what) {
  const GLenum e = glGetError();
  if (e == GL_NO_ERROR) return;
  char code[16];
  std::snprintf(code, sizeof code, "0x%04x", unsigned(e));
  throw GpuError(std::string("OpenGL error ") + code + " in " + what);
}

}  // namespace lobe::gpu
