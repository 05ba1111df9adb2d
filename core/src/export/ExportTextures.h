#pragma once
// The parameter textures of an export as OpenEXR files, in the precision of the model, every
// file written listed in `files` relative to `dir`.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "lobe/export/ExportModel.h"

namespace lobe::exports {

// The texture arrays under dir/textures: one file per category with every mip (or one file per
// mip where the chain does not reach 1 x 1), channels named after what they hold. Returns the
// manifest's `textures` object (per category: files, mip_storage, layers, channels, value_range).
nlohmann::json writeTextureArrays(const ExportModel& m, const std::filesystem::path& dir,
                                  std::vector<std::string>& files);

// One OpenEXR file of `names` channels, ZIP; with `mipmap`, tiled with every level
// given (MIPMAP_LEVELS, round down: GL's chain). Values are written as `half` or float.
void writeExr(const std::filesystem::path& path, const std::vector<std::vector<float>>& levels,
              const std::vector<std::pair<int, int>>& sizes, const std::vector<std::string>& names,
              bool half, bool mipmap);

// Engine atlases under dir/sub: per category and mip one RGBA image, the layers stacked top to
// bottom (Unity's and Godot's Texture2DArray import slices such images).
void writeAtlases(const ExportModel& m, const std::filesystem::path& dir, const std::string& sub,
                  std::vector<std::string>& files);

}  // namespace lobe::exports
