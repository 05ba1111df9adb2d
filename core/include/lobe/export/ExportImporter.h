#pragma once
// Reads an export back (docs/EXPORT.md): the manifest and the OpenEXR texture
// arrays, every mip, with constants filled in, so that the round trip can be
// rendered and compared with the project it came from (tests/gpu).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "lobe/export/ExportModel.h"
#include "lobe/synth/CoordinateSynthesis.h"

namespace lobe::exports {

struct ImportedExport {
  nlohmann::json manifest;
  ParameterLayout layout;
  int firstMip = 0;
  std::vector<ExportLevel> levels;                // finest first, layout.size() numbers per texel
  std::optional<synth::CoordinateMap> synthesis;  // section 6.3's S, where exported
};

// Throws InputError("<file>: <problem>") for a missing or inconsistent file.
ImportedExport importExport(const std::string& dir);

}  // namespace lobe::exports
