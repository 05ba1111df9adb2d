#pragma once
// What a target scene uses (docs/EXPORT.md, "Scene profiles"): the exporter reads it
// to leave out what the scene does not need. Parsed from a JSON file whose keys are
// all optional; unknown keys and bad values are InputError naming the file and key.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace lobe::exports {

enum class Precision { Half, Float };

struct SceneProfile {
  std::string path;  // for messages ("<path>: <key>: <problem>")
  // Largest on-screen density: screen pixels per texel of the finest level along an
  // edge. 1 needs mip 0; 0.25 (a pixel covers 4 x 4 texels at most) needs mip 2 and up.
  double maxTexelDensity = 1.0;
  // The SE ratio (percent, docs/MODEL.md "Metrics") the pruned export may add against
  // the full one, on every exported level.
  double errorBudgetPercent = 0.0;
  // The lights the generated shading function loops over (1..8); the same 8 without
  // a profile, so a profile that leaves it out changes nothing.
  int lights = 8;
  // A surface larger than the sample wants the coordinate map S of section 6.3
  // (texture synthesis, synth/CoordinateSynthesis.h): the export writes S for a
  // surface of synthesisWidth x synthesisHeight finest-level texels (0: 4 x the
  // exported sample each way), and its shaders read the arrays through it. A
  // synthesized size implies surfaceLargerThanSample.
  bool surfaceLargerThanSample = false;
  int synthesisWidth = 0, synthesisHeight = 0;
  std::uint64_t synthesisSeed = 1;
  Precision precision = Precision::Half;

  // The first mip level the density needs (section 6.3: mips are pyramid levels):
  // floor(-log2(density)), at least 0.
  int finestMipNeeded() const;
};

// Throws InputError("<path>: <key>: <problem>") (unknown key, wrong type, negative
// budget, density <= 0, lights outside 1..8, unknown precision, a synthesis size
// outside 1..16384 or with surface_larger_than_sample false) or
// InputError("<path>: <problem>") when the file is missing or not JSON.
SceneProfile parseSceneProfile(const std::string& path);
SceneProfile parseSceneProfile(const nlohmann::json& document, const std::string& path);

nlohmann::json toJson(const SceneProfile& profile);
const char* toString(Precision precision);  // "half", "float"

}  // namespace lobe::exports
