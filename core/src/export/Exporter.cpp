#include "lobe/export/Exporter.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>

#include "lobe/btf/TexelStore.h"
#include "lobe/io/Input.h"
#include "lobe/model/ModelConstants.h"
#include "lobe/project/Project.h"
#include "lobe/util/Error.h"

namespace lobe::exports {

namespace fs = std::filesystem;
using nlohmann::json;

const char* toString(Preset p) {
  switch (p) {
    case Preset::Exr:
      return "exr";
    case Preset::Gltf:
      return "gltf";
    case Preset::Unity:
      return "unity";
    case Preset::Unreal:
      return "unreal";
    case Preset::Godot:
      return "godot";
  }
  return "?";
}

Preset parsePreset(const std::string& name) {
  for (Preset p : {Preset::Exr, Preset::Gltf, Preset::Unity, Preset::Unreal, Preset::Godot})
    if (name == toString(p)) return p;
  throw InputError("export: --preset must be exr, gltf, unity, unreal or godot, got '" + name +
                   "'");
}

namespace {

// Writes `text` to dir/rel atomically (temporary file, then rename).
void writeText(const fs::path& dir, const std::string& rel, const std::string& text,
               std::vector<std::string>& files) {
  const fs::path path = dir / rel;
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out || !(out << text) || !out.flush()) throw WorkError(path.string() + ": cannot write");
  }
  fs::rename(tmp, path, ec);
  if (ec) throw WorkError(path.string() + ": cannot write (" + ec.message() + ")");
  files.push_back(rel);
}

// The slots of one category in storage order (layer-major, RGBA).
std::vector<int> slotsOf(const ExportModel& m, Category c) {
  std::vector<int> s;
  for (int i = 0; i < int(m.slots.size()); ++i)
    if (m.slots[std::size_t(i)].category == c) s.push_back(i);
  return s;
}

// slot -> the parameter index whose value it stores (the first one using it).
std::vector<int> slotParameter(const ExportModel& m) {
  std::vector<int> p(m.slots.size(), -1);
  for (int i = 0; i < m.layout.size(); ++i) {
    const int s = m.source[std::size_t(i)].slot;
    if (s >= 0 && p[std::size_t(s)] < 0) p[std::size_t(s)] = i;
  }
  return p;
}

// Whether the levels form a complete EXR mip chain (round-down sizes to 1 x 1).
bool completeChain(const ExportModel& m) {
  for (std::size_t i = 1; i < m.levels.size(); ++i)
    if (m.levels[i].width != std::max(1, m.levels[i - 1].width / 2) ||
        m.levels[i].height != std::max(1, m.levels[i - 1].height / 2))
      return false;
  const ExportLevel& last = m.levels.back();
  return last.width == 1 && last.height == 1;
}

std::vector<float> slotImage(const ExportModel& m, const ExportLevel& l,
                             const std::vector<int>& slots, const std::vector<int>& param,
                             int channels) {
  const int texels = l.width * l.height;
  std::vector<float> px(std::size_t(texels) * std::size_t(channels), 0.0f);
  for (int t = 0; t < texels; ++t)
    for (std::size_t c = 0; c < slots.size(); ++c)
      px[std::size_t(t) * std::size_t(channels) + c] =
          float(l.params[std::size_t(t) * std::size_t(m.layout.size()) +
                         std::size_t(param[std::size_t(slots[c])])]);
  return px;
}

void writeExr(const fs::path& path, const std::vector<std::vector<float>>& levels,
              const std::vector<std::pair<int, int>>& sizes, const std::vector<std::string>& names,
              OIIO::TypeDesc format, bool mipmap) {
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw WorkError(path.string() + ": cannot write EXR (" + OIIO::geterror() + ")");
  for (std::size_t m = 0; m < levels.size(); ++m) {
    OIIO::ImageSpec spec(sizes[m].first, sizes[m].second, int(names.size()), format);
    spec.channelnames = names;
    spec.alpha_channel = -1;
    spec.attribute("compression", "zip");
    if (mipmap) {  // OpenEXR mipmaps are tiled; levels round down, like GL's chain
      spec.tile_width = spec.tile_height = 32;
      spec.attribute("textureformat", "Plain Texture");  // what makes OIIO write levels
      spec.attribute("openexr:levelmode", 1);            // MIPMAP_LEVELS
      spec.attribute("openexr:roundingmode", 0);         // ROUND_DOWN
    }
    const auto mode = m == 0 ? OIIO::ImageOutput::Create : OIIO::ImageOutput::AppendMIPLevel;
    if (!out->open(path.string(), spec, mode) ||
        !out->write_image(OIIO::TypeDesc::FLOAT, levels[m].data()))
      throw WorkError(path.string() + ": cannot write EXR (" + out->geterror() + ")");
  }
  if (!out->close())
    throw WorkError(path.string() + ": cannot write EXR (" + out->geterror() + ")");
}

// The OpenEXR texture arrays, one file per category with every mip (or one file
// per mip where the chain does not reach 1 x 1), channels named after what they hold.
json writeTextureArrays(const ExportModel& m, const fs::path& dir,
                        std::vector<std::string>& files) {
  const std::vector<int> param = slotParameter(m);
  const bool mipmap = completeChain(m);
  const auto format = m.precision == Precision::Half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT;
  std::error_code ec;
  fs::create_directories(dir / "textures", ec);
  if (ec) throw WorkError((dir / "textures").string() + ": cannot create (" + ec.message() + ")");
  json arrays = json::object();
  for (int c = 0; c < kCategoryCount; ++c) {
    const Category cat = Category(c);
    const std::vector<int> slots = slotsOf(m, cat);
    if (slots.empty()) continue;
    std::vector<std::string> names;
    json layers = json::array();
    for (std::size_t i = 0; i < slots.size(); ++i) {
      names.push_back(m.slots[std::size_t(slots[i])].name);
      if (i % 4 == 0) layers.push_back(json::array());
      layers.back().push_back(names.back());
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    std::vector<std::vector<float>> images;
    std::vector<std::pair<int, int>> sizes;
    for (const ExportLevel& l : m.levels) {
      images.push_back(slotImage(m, l, slots, param, int(slots.size())));
      sizes.push_back({l.width, l.height});
      for (float v : images.back()) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
    }
    json fileList = json::array();
    const std::string base = std::string("textures/") + toString(cat);
    if (mipmap) {
      writeExr(dir / (base + ".exr"), images, sizes, names, format, true);
      files.push_back(base + ".exr");
      fileList.push_back(base + ".exr");
    } else {
      for (std::size_t i = 0; i < images.size(); ++i) {
        const std::string rel = base + "_mip" + std::to_string(i) + ".exr";
        writeExr(dir / rel, {images[i]}, {sizes[i]}, names, format, false);
        files.push_back(rel);
        fileList.push_back(rel);
      }
    }
    arrays[toString(cat)] = {{"files", fileList},
                             {"mip_storage", mipmap ? "exr-mipmap" : "file-per-mip"},
                             {"layers", layers},
                             {"channels", names},
                             {"value_range", {lo, hi}}};
  }
  return arrays;
}

// Engine atlases: per category and mip one RGBA image, the layers stacked top to
// bottom (Unity's and Godot's Texture2DArray import slices such images).
void writeAtlases(const ExportModel& m, const fs::path& dir, const std::string& sub,
                  std::vector<std::string>& files) {
  const std::vector<int> param = slotParameter(m);
  const auto format = m.precision == Precision::Half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT;
  std::error_code ec;
  fs::create_directories(dir / sub, ec);
  for (int c = 0; c < kCategoryCount; ++c) {
    const std::vector<int> slots = slotsOf(m, Category(c));
    if (slots.empty()) continue;
    const int layers = int((slots.size() + 3) / 4);
    for (std::size_t mip = 0; mip < m.levels.size(); ++mip) {
      const ExportLevel& l = m.levels[mip];
      const std::vector<float> px = slotImage(m, l, slots, param, 4 * layers);
      std::vector<float> atlas(std::size_t(l.width) * std::size_t(l.height) * 4 *
                               std::size_t(layers));
      for (int layer = 0; layer < layers; ++layer)
        for (int t = 0; t < l.width * l.height; ++t)
          for (int ch = 0; ch < 4; ++ch)
            atlas[(std::size_t(layer) * std::size_t(l.width * l.height) + std::size_t(t)) * 4 +
                  std::size_t(ch)] =
                px[std::size_t(t) * std::size_t(4 * layers) + std::size_t(4 * layer + ch)];
      const std::string rel =
          sub + "/" + toString(Category(c)) + "_mip" + std::to_string(mip) + ".exr";
      writeExr(dir / rel, {atlas}, {{l.width, l.height * layers}}, {"R", "G", "B", "A"}, format,
               false);
      files.push_back(rel);
    }
  }
}

json manifestOf(const ExportModel& m, const json& arrays, const ExportOptions& options,
                int projectLobes, int lights) {
  json params = json::array();
  for (int i = 0; i < m.layout.size(); ++i) {
    const ParameterSource& s = m.source[std::size_t(i)];
    json p = {{"name", m.parameterName(i)}};
    if (s.slot < 0) {
      p["constant"] = s.value;
    } else {
      const Slot& slot = m.slots[std::size_t(s.slot)];
      p["texture"] = toString(slot.category);
      p["layer"] = slot.layer;
      p["channel"] = std::string(1, "RGBA"[slot.channel]);
      p["stored_as"] = slot.name;
    }
    params.push_back(p);
  }
  json mips = json::array();
  for (std::size_t i = 0; i < m.levels.size(); ++i)
    mips.push_back({{"mip", i},
                    {"project_mip", int(i) + m.firstMip},
                    {"pyramid_level", m.levels[i].pyramidLevel},
                    {"width", m.levels[i].width},
                    {"height", m.levels[i].height}});
  double lambdaLo = 0, lambdaHi = 0, muLo = 0, muHi = 0, alphaLo = 0, alphaHi = 0;
  bool first = true;
  for (const ExportLevel& l : m.levels)
    for (int t = 0; t < l.width * l.height; ++t) {
      const double* x = l.params.data() + std::size_t(t) * std::size_t(m.layout.size());
      for (int i = 0; i < m.layout.size(); ++i) {
        const double v = x[i];
        double *lo = nullptr, *hi = nullptr;
        if (i < m.layout.xiOffset())
          lo = &muLo, hi = &muHi;
        else if (i >= m.layout.lambdaOffset() && i < m.layout.alphaOffset())
          lo = &lambdaLo, hi = &lambdaHi;
        else if (i >= m.layout.alphaOffset())
          lo = &alphaLo, hi = &alphaHi;
        if (!lo) continue;
        if (first) {
          muLo = muHi = x[0];
          lambdaLo = lambdaHi = x[m.layout.lambdaOffset()];
          alphaLo = alphaHi = x[m.layout.alphaOffset()];
          first = false;
        }
        *lo = std::min(*lo, v), *hi = std::max(*hi, v);
      }
    }
  json j;
  j["format"] = "lobe-srbf-export";
  j["version"] = 1;
  j["generator"] = std::string("lobe ") + LOBE_VERSION;
  j["preset"] = toString(options.preset);
  j["model"] =
      "rho^(l, v) = sum_j mu_j prod_n exp(lambda_jn (psi_n . xi_jn - 1)), psi_n = (alpha_1n l + "
      "alpha_2n v) / sqrt(|alpha_1n l + alpha_2n v|^2 + psi_epsilon^2) (Tsai et al. 2011, Eq. "
      "(8)/(11)/(12); docs/EXPORT.md)";
  j["lobes"] = m.layout.J;
  j["variates"] = m.layout.Np;
  j["project_lobes"] = projectLobes;
  j["lobe_origin"] = m.lobeOrigin;
  j["layout"] = "mu[J][3] | xi[J][Np][3] (unit) | lambda[J][Np] | alpha[Np][2]";
  j["parameters"] = params;
  j["textures"] = arrays;
  j["mips"] = mips;
  j["value_ranges"] = {{"mu", {muLo, muHi}},
                       {"centre", {-1.0, 1.0}},
                       {"lambda", {lambdaLo, lambdaHi}},
                       {"alpha", {alphaLo, alphaHi}}};
  j["direction_convention"] =
      "unit vectors in the surface's tangent frame, z up (the normal), x along +u, y along -v "
      "(up the image); l points towards the light, v towards the viewer";
  j["uv_convention"] = "texel (x, y) at uv ((x + 0.5) / W, (y + 0.5) / H); v = 0 is the top row";
  j["units"] =
      "rho is a reflectance ratio: reflected radiance per unit irradiance perpendicular to the "
      "light, linear RGB, as measured; lambda, alpha and centres are dimensionless";
  j["cosine_included"] = true;
  j["precision"] = toString(m.precision);
  j["guards"] = {{"psi_epsilon", model::kPsiEpsilon},
                 {"exponent_max", model::kExponentMax},
                 {"centre_norm_min", model::kCentreNormMin}};
  j["lights"] = lights;
  const bool synth = options.scene && options.scene->surfaceLargerThanSample;
  j["texture_synthesis"] = {
      {"requested", synth},
      {"implemented", false},
      {"note",
       "section 6.3's coordinate map S (Lefebvre & Hoppe 2006) is not implemented; tile "
       "the sample (repeat wrapping) instead"}};
  j["shaders"] = {{"glsl", "shaders/lobe_srbf.glsl"}, {"hlsl", "shaders/lobe_srbf.hlsl"}};
  if (options.scene) j["scene_profile"] = toJson(*options.scene);
  return j;
}

std::string base64(const std::vector<unsigned char>& data) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string s;
  for (std::size_t i = 0; i < data.size(); i += 3) {
    const unsigned v = unsigned(data[i]) << 16 | (i + 1 < data.size() ? data[i + 1] << 8 : 0) |
                       (i + 2 < data.size() ? data[i + 2] : 0);
    s += k[(v >> 18) & 63];
    s += k[(v >> 12) & 63];
    s += i + 1 < data.size() ? k[(v >> 6) & 63] : '=';
    s += i + 2 < data.size() ? k[v & 63] : '=';
  }
  return s;
}

// A glTF 2.0 scene: one plane (the sample once over its uv) whose material carries
// the LOBE_srbf_material extension (resources/schema/LOBE_srbf_material.schema.json).
json gltfScene(const ExportModel& m, const json& arrays) {
  const float pos[12] = {-1, 0, 1, 1, 0, 1, 1, 0, -1, -1, 0, -1};
  const float nrm[12] = {0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0};
  const float tan[16] = {1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1, 1, 0, 0, 1};
  const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
  const std::uint16_t idx[6] = {0, 1, 2, 0, 2, 3};
  std::vector<unsigned char> bytes;
  auto append = [&](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    bytes.insert(bytes.end(), b, b + n);
  };
  append(pos, sizeof pos);
  append(nrm, sizeof nrm);
  append(tan, sizeof tan);
  append(uv, sizeof uv);
  append(idx, sizeof idx);
  json views = json::array(), accessors = json::array();
  std::size_t offset = 0;
  auto view = [&](std::size_t length, int target) {
    views.push_back(
        {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", length}, {"target", target}});
    offset += length;
    return int(views.size()) - 1;
  };
  const int vPos = view(sizeof pos, 34962), vNrm = view(sizeof nrm, 34962),
            vTan = view(sizeof tan, 34962), vUv = view(sizeof uv, 34962),
            vIdx = view(sizeof idx, 34963);
  accessors.push_back({{"bufferView", vPos},
                       {"componentType", 5126},
                       {"count", 4},
                       {"type", "VEC3"},
                       {"min", {-1.0, 0.0, -1.0}},
                       {"max", {1.0, 0.0, 1.0}}});
  accessors.push_back(
      {{"bufferView", vNrm}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}});
  accessors.push_back(
      {{"bufferView", vTan}, {"componentType", 5126}, {"count", 4}, {"type", "VEC4"}});
  accessors.push_back(
      {{"bufferView", vUv}, {"componentType", 5126}, {"count", 4}, {"type", "VEC2"}});
  accessors.push_back(
      {{"bufferView", vIdx}, {"componentType", 5123}, {"count", 6}, {"type", "SCALAR"}});
  json textureArrays = json::array();
  for (const auto& [category, a] : arrays.items())
    textureArrays.push_back({{"category", category},
                             {"uris", a["files"]},
                             {"layers", a["layers"].size()},
                             {"mipLevels", m.levels.size()}});
  json ext = {
      {"manifest", "manifest.json"},
      {"lobes", m.layout.J},
      {"variates", m.layout.Np},
      {"precision", toString(m.precision)},
      {"cosineIncluded", true},
      {"textureArrays", textureArrays},
      {"shaders", {{"glsl", "shaders/lobe_srbf.glsl"}, {"hlsl", "shaders/lobe_srbf.hlsl"}}}};
  json g;
  g["asset"] = {{"version", "2.0"}, {"generator", std::string("lobe ") + LOBE_VERSION}};
  g["extensionsUsed"] = {"LOBE_srbf_material"};
  g["scene"] = 0;
  g["scenes"] = {{{"nodes", {0}}}};
  g["nodes"] = {{{"mesh", 0}, {"name", "lobe_sample"}}};
  g["meshes"] = {
      {{"name", "plane"},
       {"primitives",
        {{{"attributes", {{"POSITION", 0}, {"NORMAL", 1}, {"TANGENT", 2}, {"TEXCOORD_0", 3}}},
          {"indices", 4},
          {"material", 0},
          {"mode", 4}}}}}};
  // Viewers without the extension show a neutral grey.
  g["materials"] = {{{"name", "lobe_srbf"},
                     {"pbrMetallicRoughness",
                      {{"baseColorFactor", {0.5, 0.5, 0.5, 1.0}},
                       {"metallicFactor", 0.0},
                       {"roughnessFactor", 0.6}}},
                     {"extensions", {{"LOBE_srbf_material", ext}}}}};
  g["buffers"] = {{{"byteLength", bytes.size()},
                   {"uri", "data:application/octet-stream;base64," + base64(bytes)}}};
  g["bufferViews"] = views;
  g["accessors"] = accessors;
  return g;
}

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

// The measured pyramid of the project's input, aligned with the full model's mips,
// or empty (with a warning) when there is none that matches.
struct InputPyramid {
  std::unique_ptr<Pyramid> pyramid;
  Sampling sampling = Sampling::ubo2003();
  std::vector<const TexelStore*> levels;
  std::string spec;
};

InputPyramid openInputPyramid(const Project& project, const ExportOptions& options,
                              const ExportModel& full, std::vector<std::string>& warnings) {
  InputPyramid p;
  p.spec = options.input.empty() ? project.input : options.input;
  if (p.spec == "none" || p.spec.empty()) return p;
  try {
    const auto source = io::openInput(p.spec);
    TexelStore finest = io::inputStore(*source);
    p.sampling = finest.sampling();
    if (finest.width() != project.width || finest.height() != project.height) {
      warnings.push_back(p.spec + ": " + std::to_string(finest.width()) + "x" +
                         std::to_string(finest.height()) + " texels, the project " +
                         std::to_string(project.width) + "x" + std::to_string(project.height) +
                         ": refitting against the model");
      return p;
    }
    p.pyramid = std::make_unique<Pyramid>(Pyramid::build(TexelStore::open(finest.path())));
    for (const ExportLevel& l : full.levels) {
      if (l.pyramidLevel >= p.pyramid->levelCount()) break;
      const TexelStore& s = p.pyramid->level(l.pyramidLevel);
      if (s.width() != l.width || s.height() != l.height) break;
      p.levels.push_back(&s);
    }
    if (p.levels.size() != full.levels.size()) {
      warnings.push_back(p.spec +
                         ": its pyramid does not match the project's levels: refitting "
                         "against the model");
      p.levels.clear();
    }
  } catch (const InputError& e) {
    if (!options.input.empty()) throw;  // asked for explicitly: an error
    warnings.push_back(std::string(e.what()) + ": refitting against the model");
    p.sampling = Sampling::ubo2003();
  }
  return p;
}

}  // namespace

ExportReport exportProject(const Project& project, const ExportOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.outputDir.empty()) throw InputError("export: -o DIR is required");
  const fs::path dir = options.outputDir;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw WorkError(dir.string() + ": exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw WorkError(dir.string() + ": cannot create the folder" +
                    (ec ? " (" + ec.message() + ")" : ""));
  const ParameterLayout L = project.settings.layout();
  if (project.width <= 0 || project.height <= 0 ||
      project.params.size() != std::size_t(project.width * project.height * L.size()))
    throw InputError("export: the project holds no fitted parameters of its size");

  ExportReport report;
  const Precision precision = options.scene ? options.scene->precision : Precision::Half;
  const ExportModel full = fullModel(L, projectMips(project), Precision::Half);
  InputPyramid input = openInputPyramid(project, options, full, report.warnings);
  const RefitTargets targets{input.sampling, input.levels};

  ExportModel model = full;
  PruneReport prune;
  if (options.scene) {
    const ExportModel base =
        precision == Precision::Half ? full : fullModel(L, projectMips(project), precision);
    model = pruneModel(base, *options.scene, targets, prune);
  }

  const int lights = options.scene ? options.scene->lights : 8;
  const json arrays = writeTextureArrays(model, dir, report.files);
  json manifest = manifestOf(model, arrays, options, L.J, lights);
  writeText(dir, "manifest.json", manifest.dump(2) + "\n", report.files);
  ShaderOptions so;
  so.maxLights = lights;
  so.language = ShaderLanguage::Glsl;
  writeText(dir, "shaders/lobe_srbf.glsl", generateShader(model, so, options.shaderSource),
            report.files);
  so.language = ShaderLanguage::Hlsl;
  const std::string hlsl = generateShader(model, so, options.shaderSource);
  writeText(dir, "shaders/lobe_srbf.hlsl", hlsl, report.files);
  switch (options.preset) {
    case Preset::Exr:
      break;
    case Preset::Gltf:
      writeText(dir, "scene.gltf", gltfScene(model, arrays).dump(2) + "\n", report.files);
      break;
    case Preset::Unity:
      writeAtlases(model, dir, "unity", report.files);
      writeText(dir, "shaders/LobeSrbf.hlsl",
                hlsl + options.shaderSource("export/unity_custom_function.hlsl"), report.files);
      break;
    case Preset::Unreal:
      writeAtlases(model, dir, "unreal", report.files);
      writeText(dir, "shaders/LobeSrbf.ush", hlsl, report.files);
      break;
    case Preset::Godot:
      writeAtlases(model, dir, "godot", report.files);
      so.language = ShaderLanguage::Godot;
      writeText(dir, "shaders/lobe_srbf.gdshader", generateShader(model, so, options.shaderSource),
                report.files);
      break;
  }
  writeText(dir, "README.md", readmeText(options.preset, model, arrays), report.files);

  // What it cost: bytes and SE ratios before (the full export) and after.
  json r;
  r["preset"] = toString(options.preset);
  r["output"] = dir.string();
  r["scene_profile"] = options.scene ? toJson(*options.scene) : json(nullptr);
  r["lobes_before"] = L.J;
  r["lobes_after"] = model.layout.J;
  r["variates"] = L.Np;
  r["mips_before"] = full.levels.size();
  r["mips_after"] = model.levels.size();
  r["numbers_per_texel_before"] = full.slots.size();
  r["numbers_per_texel_after"] = model.slots.size();
  r["bytes_before"] = full.textureBytes();
  r["bytes_after"] = model.textureBytes();
  r["size_ratio"] =
      model.textureBytes() > 0 ? double(full.textureBytes()) / double(model.textureBytes()) : 0.0;
  std::uintmax_t fileBytes = 0;
  for (const std::string& f : report.files)
    if (f.rfind("textures/", 0) == 0) fileBytes += fs::file_size(dir / f, ec);
  r["bytes_exr_files_after"] = fileBytes;
  // SE ratios on the finest exported level (and that level of the full export).
  const LevelErrors e = levelErrors(model, full, 0, targets);
  r["se_vs_full_percent"] = e.seVsFullPercent;
  r["se_vs_full_percent_max_level"] = options.scene ? prune.seVsFullPercent : 0.0;
  r["error_budget_percent"] = options.scene ? options.scene->errorBudgetPercent : 0.0;
  r["se_reference"] = input.levels.empty() ? "model" : "input";
  if (!input.levels.empty()) {
    r["input"] = input.spec;
    r["se_ratio_percent_before"] = e.seFullVsInputPercent;
    r["se_ratio_percent_after"] = e.seVsInputPercent;
  } else {
    r["se_ratio_percent_before"] = nullptr;
    r["se_ratio_percent_after"] = nullptr;
  }
  json left = json::object();
  json dropped = json::array();
  for (int j : prune.droppedLobes)
    dropped.push_back(
        {{"lobe", j}, {"max_contribution_percent", prune.lobeContribution[std::size_t(j)]}});
  left["lobes"] = dropped;
  left["constant_maps"] = prune.constantMaps;
  left["grey_lobes"] = prune.greyLobes;
  json folded = json::array();
  for (const auto& [n, name] : prune.foldedAlphas)
    folded.push_back({{"variate", n}, {"parameterization", name}});
  left["folded_alphas"] = folded;
  left["mips"] = prune.droppedMips;
  r["left_out"] = left;
  r["tolerance_scale"] = prune.toleranceScale;
  r["refit_target"] = options.scene ? (prune.refitAgainstInput ? "input" : "model") : "none";
  r["texture_synthesis"] = manifest["texture_synthesis"];
  r["warnings"] = report.warnings;
  r["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r["version"] = LOBE_VERSION;
  report.json = r;
  report.files.push_back("export_report.json");
  r["files"] = report.files;
  report.json = r;
  writeText(dir, "export_report.json", r.dump(2) + "\n", report.files);
  report.files.pop_back();  // listed once
  return report;
}

std::string summary(const ExportReport& report) {
  const json& r = report.json;
  char buf[512];
  std::string s;
  std::snprintf(buf, sizeof buf, "export %s -> %s: %d files\n",
                r["preset"].get<std::string>().c_str(), r["output"].get<std::string>().c_str(),
                int(report.files.size()));
  s += buf;
  std::snprintf(buf, sizeof buf, "  lobes %d -> %d, mips %d -> %d, numbers per texel %d -> %d\n",
                r["lobes_before"].get<int>(), r["lobes_after"].get<int>(),
                r["mips_before"].get<int>(), r["mips_after"].get<int>(),
                r["numbers_per_texel_before"].get<int>(), r["numbers_per_texel_after"].get<int>());
  s += buf;
  std::snprintf(buf, sizeof buf, "  texture bytes %zu -> %zu (%.2fx smaller)\n",
                r["bytes_before"].get<std::size_t>(), r["bytes_after"].get<std::size_t>(),
                r["size_ratio"].get<double>());
  s += buf;
  const json& left = r["left_out"];
  std::snprintf(
      buf, sizeof buf,
      "  left out: %d lobes, %d constant maps, %d grey lobes, %d folded alphas, %d mips\n",
      int(left["lobes"].size()), int(left["constant_maps"].size()), int(left["grey_lobes"].size()),
      int(left["folded_alphas"].size()), int(left["mips"].size()));
  s += buf;
  if (r["se_ratio_percent_before"].is_number())
    std::snprintf(
        buf, sizeof buf,
        "  SE ratio vs input %.4f%% -> %.4f%%; vs the full export %.4f%% (budget %.4f%%)\n",
        r["se_ratio_percent_before"].get<double>(), r["se_ratio_percent_after"].get<double>(),
        r["se_vs_full_percent_max_level"].get<double>(), r["error_budget_percent"].get<double>());
  else
    std::snprintf(
        buf, sizeof buf,
        "  SE ratio vs the full export %.4f%% (budget %.4f%%); no input to compare with\n",
        r["se_vs_full_percent_max_level"].get<double>(), r["error_budget_percent"].get<double>());
  s += buf;
  return s;
}

}  // namespace lobe::exports
