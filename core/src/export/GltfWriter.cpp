// scene.gltf of the gltf preset (docs/EXPORT.md, "Presets").

#include "GltfWriter.h"

#include <cstdint>

#include "Base64.h"

namespace lobe::exports {

using nlohmann::json;

json gltfScene(const ExportModel& m, const json& arrays, const std::vector<std::string>& fallback) {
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
  // Viewers without the extension show the fitted metallic-roughness fallback: trilinear,
  // repeat (the sample tiles), like the parameter arrays.
  json images = json::array(), textures = json::array();
  for (const std::string& uri : fallback) {
    images.push_back({{"uri", uri}, {"mimeType", "image/png"}});
    textures.push_back({{"source", images.size() - 1}, {"sampler", 0}});
  }
  g["images"] = images;
  g["textures"] = textures;
  g["samplers"] = {{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 10497}, {"wrapT", 10497}}};
  g["materials"] = {{{"name", "lobe_srbf"},
                     {"pbrMetallicRoughness",
                      {{"baseColorTexture", {{"index", 0}}},
                       {"metallicRoughnessTexture", {{"index", 1}}},
                       {"metallicFactor", 1.0},
                       {"roughnessFactor", 1.0}}},
                     {"normalTexture", {{"index", 2}}},
                     {"extensions", {{"LOBE_srbf_material", ext}}}}};
  g["buffers"] = {{{"byteLength", bytes.size()},
                   {"uri", "data:application/octet-stream;base64," + base64(bytes)}}};
  g["bufferViews"] = views;
  g["accessors"] = accessors;
  return g;
}

}  // namespace lobe::exports
