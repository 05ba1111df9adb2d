#pragma once
// manifest.json of an export: the layout, where each parameter is stored (a texture-array
// channel or a constant), the mips, value ranges and conventions (docs/EXPORT.md).

#include <nlohmann/json.hpp>

#include "lobe/export/ExportModel.h"
#include "lobe/export/Exporter.h"

namespace lobe::exports {

// `arrays` is writeTextureArrays' result; `projectLobes` the project's J before pruning, `lights`
// the light count compiled into the shaders.
nlohmann::json manifestOf(const ExportModel& m, const nlohmann::json& arrays,
                          const ExportOptions& options, int projectLobes, int lights);

}  // namespace lobe::exports
