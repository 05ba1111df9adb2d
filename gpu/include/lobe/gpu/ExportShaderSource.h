#pragma once
// The shaders/ files the exporter generates engine shaders from
// (core/export/ShaderGenerator.h), read from this build's embedded copy.

#include <string>
#include <string_view>

namespace lobe::gpu {

// The text of shaders/PATH; throws GpuError if the build has no such file.
std::string embeddedShaderSource(std::string_view path);

}  // namespace lobe::gpu
