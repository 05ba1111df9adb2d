#pragma once
// The gradient backend by name, for `lobe fit`, `lobe eval` and lobe-studio's fit
// panel alike: cpu, gl (the OpenGL 4.3 compute backend on a headless context that
// the calling thread then owns) or auto (gl where it is available, else cpu).

#include <memory>
#include <string>

#include "lobe/fit/GradientBackend.h"

namespace lobe::gpu {

struct BackendChoice {
  std::unique_ptr<GradientBackend> backend;
  std::string glRenderer;  // GL_RENDERER when the gl backend runs; empty otherwise
  // Why auto fell back to cpu ("OpenGL 4.3 core is not available (...)"); empty if
  // it did not.
  std::string fallback;
};

// Throws InputError "COMMAND: --backend must be cpu, gl or auto, got 'NAME'" for any
// other name, and "COMMAND: --backend gl: WHY" when gl is asked for and there is no
// GL 4.3 core context.
BackendChoice chooseBackend(const std::string& name, const std::string& command);

}  // namespace lobe::gpu
