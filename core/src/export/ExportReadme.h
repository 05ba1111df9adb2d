#pragma once
// README.md of an export: what the files hold and how to import them into the preset's engine.

#include <nlohmann/json.hpp>
#include <string>

#include "lobe/export/ExportModel.h"
#include "lobe/export/Exporter.h"

namespace lobe::exports {

// Filled from the templates of core/resources/export: README.md.in, then the preset's section
// (files.md.in for exr and gltf, with gltf-scene.md.in for gltf; unity.md.in, unreal.md.in,
// godot.md.in). `manifest` is the export's manifest (textures, value ranges, lights).
std::string readmeText(Preset preset, const ExportModel& m, const nlohmann::json& manifest);

}  // namespace lobe::exports
