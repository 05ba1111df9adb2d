#pragma once
// The OpenGL 4.3 core context that every GPU object lives in: created headless
// through EGL (Mesa's surfaceless platform, or an EGL device on a GPU machine),
// or adopted from the GUI's current context. One thread owns it; GPU objects
// check that they are used on that thread.

#include <memory>
#include <string>
#include <thread>

#include "lobe/util/Error.h"

namespace lobe::gpu {

// No usable GL 4.3 context: the CLI falls back to the CPU backend with a
// warning, or exits with code 2 when --backend gl was asked for.
class GpuUnavailable : public InputError {
 public:
  using InputError::InputError;
};

// A shader failed to compile or link, or a GL call failed: a bug in the project or
// the driver, reported with the file and line the driver named.
class GpuError : public WorkError {
 public:
  using WorkError::WorkError;
};

class GlContext {
 public:
  ~GlContext();
  GlContext(const GlContext&) = delete;
  GlContext& operator=(const GlContext&) = delete;

  // A new headless context, current on the calling thread. Throws GpuUnavailable
  // (one line naming what is missing) when no GL 4.3 core context can be made.
  // `debug` asks for a debug context; its messages go to the project logger.
  static std::unique_ptr<GlContext> createHeadless(bool debug = false);
  // Wraps the context current on this thread (the GUI's), without owning it.
  static std::unique_ptr<GlContext> adoptCurrent();

  // Makes the context current on the calling thread, which must be its owner.
  void makeCurrent();
  // Throws GpuError unless called on the owning thread with this context current.
  void checkCurrent() const;
  bool isOwner() const { return std::this_thread::get_id() == owner_; }

  // GL_RENDERER / GL_VERSION, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
  const std::string& renderer() const { return renderer_; }
  const std::string& version() const { return version_; }
  // Limits the compute and render code size themselves by.
  int maxComputeSharedBytes() const { return maxComputeShared_; }
  int maxArrayTextureLayers() const { return maxArrayLayers_; }
  int maxTextureSize() const { return maxTextureSize_; }

 private:
  GlContext() = default;
  void queryAndInstallDebug(bool debug);

  struct Egl;
  std::unique_ptr<Egl> egl_;  // null for an adopted context
  std::thread::id owner_;
  std::string renderer_, version_;
  int maxComputeShared_ = 0, maxArrayLayers_ = 0, maxTextureSize_ = 0;
};

// Throws GpuError naming `what` if glGetError reports an error (after setup
// calls, not inside loops).
void checkGlError(const char* what);

}  // namespace lobe::gpu
