#pragma once
// The reconstruction function of an export in GLSL, HLSL and Godot's shading
// language, generated from the one SRBF evaluation the renderer and the fitter use
// (shaders/common/srbf.glsl) and small per-language headers (shaders/export/):
// no second hand-written copy of the model. The generated accessors are
// specialised to the export: J, Np and every constant parameter are compiled in,
// the rest is read from the texture arrays (docs/EXPORT.md, "Shader code").

#include <functional>
#include <string>
#include <string_view>

#include "lobe/export/ExportModel.h"

namespace lobe::exports {

// Glsl: #version 430 core, 300 es or Vulkan 450 (the includer's choice); Hlsl: generic
// (global textures and lobeSampler); Unity: a Shader Graph Custom Function file;
// Unreal: a Custom node include (textures as node inputs); Godot: a .gdshader.
enum class ShaderLanguage { Glsl, Hlsl, Unity, Unreal, Godot };

// Reads a file of shaders/ by its path relative to it ("common/srbf.glsl"); the
// CLI and the GUI pass gpu::embeddedShaderSource (the build's embedded copy).
using ShaderSourceReader = std::function<std::string(std::string_view path)>;

struct ShaderOptions {
  ShaderLanguage language = ShaderLanguage::Glsl;
  int maxLights = 8;  // the shading function's light loop
  // Section 6.3's coordinate map S (docs/EXPORT.md, "Texture synthesis"): the
  // surface's size in finest-level texels and the mips lookups may read (0: none,
  // the shaders read the arrays directly).
  int surfaceWidth = 0, surfaceHeight = 0, synthesisMips = 0;
};

// The complete text of the generated shader (a library for GLSL and HLSL: no
// #version, no entry point; a `shader_type spatial` material for Godot).
std::string generateShader(const ExportModel& model, const ShaderOptions& options,
                           const ShaderSourceReader& read);

}  // namespace lobe::exports
