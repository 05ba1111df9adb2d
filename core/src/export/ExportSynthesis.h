#pragma once
// Section 6.3's coordinate map S of an export (docs/EXPORT.md, "Texture
// synthesis"): synthesized for the scene profile's surface from the exported
// finest level, written as textures/synthesis.exr with its own mips.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "lobe/export/ExportModel.h"
#include "lobe/export/SceneProfile.h"
#include "lobe/synth/CoordinateSynthesis.h"

namespace lobe::exports {

// S for `profile`, or none where it does not ask for a surface larger than the
// sample. `full` is the unpruned model (its level model.firstMip gives the features).
std::optional<synth::CoordinateMap> exportSynthesis(const ExportModel& model,
                                                    const ExportModel& full,
                                                    const std::optional<SceneProfile>& profile);

// Writes dir/textures/synthesis.exr (half, or float where the sample is wider than
// 2048 texels: the integers half holds exactly) and returns the manifest's
// `texture_synthesis` object; without a map, the object says none was requested.
nlohmann::json writeSynthesis(const std::optional<synth::CoordinateMap>& map,
                              const ExportModel& model, const std::filesystem::path& dir,
                              std::vector<std::string>& files);

// Writes dir/SUB/synthesis.exr, S's finest level alone (the engines' importers
// would average coordinates into mips: their shaders compute S's mips from it), with
// the precision of textures/synthesis.exr. Nothing without a map.
void writeSynthesisFinest(const std::optional<synth::CoordinateMap>& map,
                          const std::filesystem::path& dir, const std::string& sub,
                          std::vector<std::string>& files);

// The number of mips S's file holds and the shaders read (the surface's chain to
// 1 x 1; lookups clamp to the parameters' coarsest mip).
int synthesisMipCount(const synth::CoordinateMap& map);

}  // namespace lobe::exports
