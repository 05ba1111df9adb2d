// Section 6.3's coordinate map S of an export (ExportSynthesis.h; docs/EXPORT.md,
// "Texture synthesis").

#include "ExportSynthesis.h"

#include <algorithm>

#include "ExportTextures.h"

namespace lobe::exports {

using nlohmann::json;

std::optional<synth::CoordinateMap> exportSynthesis(const ExportModel& model,
                                                    const ExportModel& full,
                                                    const std::optional<SceneProfile>& profile) {
  if (!profile || !profile->surfaceLargerThanSample || model.levels.empty()) return std::nullopt;
  const ExportLevel& sample = full.levels[std::size_t(model.firstMip)];
  synth::SynthesisSettings s;
  s.width =
      profile->synthesisWidth > 0 ? profile->synthesisWidth : std::min(16384, 4 * sample.width);
  s.height =
      profile->synthesisHeight > 0 ? profile->synthesisHeight : std::min(16384, 4 * sample.height);
  s.seed = profile->synthesisSeed;
  return synth::synthesizeCoordinates(
      synth::appearanceFeatures(full.layout, sample.width, sample.height, sample.params.data()), s);
}

int synthesisMipCount(const synth::CoordinateMap& map) {
  int n = 1;
  while ((std::max(map.width, map.height) >> n) > 0) ++n;
  return n;
}

namespace {

// Half holds the integers up to 2048 exactly.
bool storedAsHalf(const synth::CoordinateMap& map) {
  return std::max(map.sampleWidth, map.sampleHeight) <= 2048;
}

}  // namespace

void writeSynthesisFinest(const std::optional<synth::CoordinateMap>& map,
                          const std::filesystem::path& dir, const std::string& sub,
                          std::vector<std::string>& files) {
  if (!map) return;
  const std::string rel = sub + "/synthesis.exr";
  writeExr(dir / rel, {std::vector<float>(map->xy.begin(), map->xy.end())},
           {{map->width, map->height}}, {"S.x", "S.y"}, storedAsHalf(*map), false);
  files.push_back(rel);
}

json writeSynthesis(const std::optional<synth::CoordinateMap>& map, const ExportModel& model,
                    const std::filesystem::path& dir, std::vector<std::string>& files) {
  if (!map)
    return {{"requested", false},
            {"implemented", true},
            {"note", "no surface larger than the sample was asked for: tile the sample"}};
  const std::vector<synth::CoordinateMap> mips =
      synth::coordinateMips(*map, synthesisMipCount(*map));
  std::vector<std::vector<float>> images;
  std::vector<std::pair<int, int>> sizes;
  for (const synth::CoordinateMap& m : mips) {
    images.emplace_back(m.xy.begin(), m.xy.end());
    sizes.push_back({m.width, m.height});
  }
  const bool half = storedAsHalf(*map);
  const std::string rel = "textures/synthesis.exr";
  writeExr(dir / rel, images, sizes, {"S.x", "S.y"}, half, true);
  files.push_back(rel);
  return {{"requested", true},
          {"implemented", true},
          {"file", rel},
          {"channels", {"S.x", "S.y"}},
          {"stored_as", half ? "half" : "float"},
          {"width", map->width},
          {"height", map->height},
          {"sample_width", map->sampleWidth},
          {"sample_height", map->sampleHeight},
          {"mips", int(mips.size())},
          {"parameter_mips", int(model.levels.size())},
          {"periodic", map->periodic},
          {"algorithm",
           "parallel multi-resolution synthesis with jitter and k-coherent correction (Lefebvre & "
           "Hoppe 2005) in appearance space (principal components of each texel's rho^ at 81 "
           "pairs; Lefebvre & Hoppe 2006)"},
          {"convention",
           "texel p of mip m holds (x, y), the integer texel of the parameter arrays' mip m that "
           "surface texel p of mip m shows (mip m of the surface is max(1, size >> m)); uv spans "
           "the surface; take the level of detail from the surface uv's derivatives (GL's "
           "formula, in surface texels), clamp it to min(mips, parameter_mips) - 1, narrow the "
           "blend of its two mips to the middle half of the level interval (lod' = floor(lod) + "
           "clamp(2 fract(lod) - 1/2, 0, 1)), read S with texelFetch (no filtering) at the 4 "
           "bilinear taps of the surface on each of the two mips around lod' and blend the "
           "parameters of the sample texels with the taps' trilinear weights at lod'"}};
}

}  // namespace lobe::exports
