#include "lobe/gpu/BackendChoice.h"

#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/GlGradientBackend.h"
#include "lobe/util/Error.h"

namespace lobe::gpu {

BackendChoice chooseBackend(const std::string& name, const std::string& command) {
  if (name != "cpu" && name != "gl" && name != "auto")
    throw InputError(command + ": --backend must be cpu, gl or auto, got '" + name + "'");
  BackendChoice choice;
  if (name != "cpu") {
    try {
      auto gl = std::make_unique<GlGradientBackend>();
      choice.glRenderer = gl->context().renderer();
      choice.backend = std::move(gl);
      return choice;
    } catch (const GpuUnavailable& e) {
      const std::string kWhat = "OpenGL 4.3 core is not available";
      std::string why = e.what();
      if (why.rfind(kWhat, 0) != 0) why = kWhat + " (" + why + ")";
      if (name == "gl") throw InputError(command + ": --backend gl: " + why);
      choice.fallback = why;
    }
  }
  choice.backend = std::make_unique<CpuGradientBackend>();
  return choice;
}

}  // namespace lobe::gpu
