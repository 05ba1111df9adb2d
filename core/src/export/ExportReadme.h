#pragma once
// README.md of an export: what the files hold and how to import them into the preset's engine.

#include <nlohmann/json.hpp>
#include <string>

#include "lobe/export/ExportModel.h"
#include "lobe/export/Exporter.h"

namespace lobe::exports {

// `arrays` is writeTextureArrays' result.
std::string readmeText(Preset preset, const ExportModel& m, const nlohmann::json& arrays);

}  // namespace lobe::exports
