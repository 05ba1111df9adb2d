#pragma once
// The glTF 2.0 scene of the gltf preset.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lobe/export/ExportModel.h"

namespace lobe::exports {

// One plane (the sample once over its uv, its buffer embedded as a data URI) whose material
// carries the LOBE_srbf_material extension (resources/schema/LOBE_srbf_material.schema.json),
// naming the texture arrays of `arrays` (writeTextureArrays' result) by URI. The material's
// pbrMetallicRoughness and normalTexture are the fallback's PNGs (`fallback`: base colour,
// metallic-roughness, normal; writePbrTextures' result), what viewers without the extension show.
nlohmann::json gltfScene(const ExportModel& m, const nlohmann::json& arrays,
                         const std::vector<std::string>& fallback);

}  // namespace lobe::exports
