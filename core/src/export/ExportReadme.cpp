#include "ExportReadme.h"

namespace lobe::exports {

using nlohmann::json;

std::string readmeText(Preset preset, const ExportModel& m, const json& arrays) {
  std::string s = "# Lobe Studio export (" + std::string(toString(preset)) + ")\n\n";
  s += "A BTF as a sum of products of spherical Gaussians (Tsai et al. 2011): J = " +
       std::to_string(m.layout.J) + " lobes, Np = " + std::to_string(m.layout.Np) +
       " variates. `manifest.json` lists every parameter: a texture-array channel or a constant "
       "compiled into the shaders. `export_report.json` says what was left out. Directions are "
       "unit vectors in the tangent frame, z up; the values hold the cosine (no N.L factor). "
       "Texture row 0 is v = 0 (flip v if your engine's uv starts at the bottom).\n\n";
  s += "Texture arrays (layer L, channels RGBA):\n";
  for (const auto& [cat, a] : arrays.items())
    s += "- " + cat + ": " + std::to_string(a["layers"].size()) + " layers\n";
  s += "\nThe mips are the fitted pyramid levels (section 6.3): import them as they are; do not "
       "let the engine regenerate mips by averaging.\n\n";
  switch (preset) {
    case Preset::Exr:
    case Preset::Gltf:
      s += "## Files\n\n- `textures/*.exr`: half-float OpenEXR, one file per category, every mip "
           "level in the file (tiled MIPMAP), channels named after what they hold "
           "(`lobe3.centre1.X`).\n- `shaders/lobe_srbf.glsl`, `shaders/lobe_srbf.hlsl`: "
           "`lobeReconstruct(uv, l, v)` and `lobeRadiance(...)`.\n";
      if (preset == Preset::Gltf)
        s += "- `scene.gltf`: a plane whose material carries `LOBE_srbf_material` (schema: "
             "resources/schema/LOBE_srbf_material.schema.json of Lobe Studio). Viewers without "
             "the extension show the grey fallback.\n";
      break;
    case Preset::Unity:
      s += "## Unity\n\n1. Copy `unity/` into `Assets/`. For each `<category>_mip0.exr`: Texture "
           "Type Default, Texture Shape 2D Array, Columns 1, Rows = the layer count above, sRGB "
           "off, Compression None, Filter Mode Trilinear, Generate Mip Maps off if you copy the "
           "fitted mips in by script (`<category>_mipN.exr` are mip N; Texture2DArray.SetPixelData "
           "per mip), or on for a quick look (averaged mips, slightly different filtering).\n"
           "2. Add `shaders/LobeSrbf.hlsl` to a Shader Graph Custom Function node (Type File, "
           "Name `LobeReconstruct`, precision Float), or `#include` it in an HLSL shader, binding "
           "`lobeCoefficients`, `lobeCentres`, `lobeAlphas` and a trilinear `lobeSampler`.\n"
           "3. Pass uv, and the light and view directions in the tangent frame (z = normal).\n";
      break;
    case Preset::Unreal:
      s += "## Unreal Engine\n\n1. Import `unreal/<category>_mipN.exr` (Compression Settings HDR, "
           "sRGB off) and build a Texture 2D Array per category from the layers (the atlas stacks "
           "layers top to bottom; split it, or use Texture2DArray from slices).\n"
           "2. Add `shaders/LobeSrbf.ush` under a shader directory mapped by your project, and a "
           "Custom material node with Include File Paths = LobeSrbf.ush, inputs `uv`, `l`, `v`, "
           "the arrays as `lobeCoefficients`, `lobeCentres`, `lobeAlphas`, and Code:\n\n"
           "       return lobeReconstruct(uv, l, v);\n\n"
           "   Before the include, `#define LOBE_NO_TEXTURE_DECLARATIONS` and `#define "
           "LOBE_FETCH(tex, layer) tex.Sample(tex##Sampler, float3(lobeUv, float(layer)))` so the "
           "node's own texture parameters are used.\n";
      break;
    case Preset::Godot:
      s += "## Godot 4\n\n1. Import each `godot/<category>_mip0.exr` as Texture2DArray (Import "
           "dock: Slices Vertical = the layer count above, Horizontal 1; Mipmaps off for the "
           "fitted mips, or on for a quick look).\n2. Create a ShaderMaterial with "
           "`shaders/lobe_srbf.gdshader` and assign the arrays to `lobeCoefficients`, "
           "`lobeCentres`, `lobeAlphas`. The shader replaces Godot's BRDF in light(). Not run "
           "in Godot here: the shader is generated from the same source as the GLSL one, which "
           "the tests compile.\n";
      break;
  }
  return s;
}

}  // namespace lobe::exports
