#include "lobe/gpu/ExportShaderSource.h"

#include "lobe/gpu/ShaderLibrary.h"

namespace lobe::gpu {

std::string embeddedShaderSource(std::string_view path) {
  return std::string(ShaderLibrary::embedded().text(path));
}

}  // namespace lobe::gpu
