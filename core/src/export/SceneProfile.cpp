#include "lobe/export/SceneProfile.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <vector>

#include "lobe/util/Error.h"

namespace lobe::exports {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& key,
                       const std::string& problem) {
  throw InputError(path + ": " + key + ": " + problem);
}

double number(const nlohmann::json& v, const std::string& path, const std::string& key) {
  if (!v.is_number() || !std::isfinite(v.get<double>())) fail(path, key, "expected a number");
  return v.get<double>();
}

}  // namespace

int SceneProfile::finestMipNeeded() const {
  // A pixel covers 1 / density texels along an edge; the hardware's level of detail
  // is log2 of that, and trilinear filtering reads floor(lod) and the next level.
  // The 1e-9 keeps an exact power of two (0.25 -> 2) from rounding down.
  return std::max(0, int(std::floor(-std::log2(maxTexelDensity) + 1e-9)));
}

SceneProfile parseSceneProfile(const nlohmann::json& doc, const std::string& path) {
  if (!doc.is_object()) throw InputError(path + ": a scene profile must be a JSON object");
  static const std::vector<std::string> known = {
      "max_texel_density", "error_budget_percent", "lights",   "surface_larger_than_sample",
      "synthesis_size",    "synthesis_seed",       "precision"};
  SceneProfile p;
  p.path = path;
  for (const auto& [key, value] : doc.items()) {
    if (std::find(known.begin(), known.end(), key) == known.end())
      fail(path, key,
           "unknown key (known: max_texel_density, error_budget_percent, lights, "
           "surface_larger_than_sample, synthesis_size, synthesis_seed, precision)");
    if (key == "max_texel_density") {
      p.maxTexelDensity = number(value, path, key);
      if (p.maxTexelDensity <= 0) fail(path, key, "must be > 0 (screen pixels per texel)");
    } else if (key == "error_budget_percent") {
      p.errorBudgetPercent = number(value, path, key);
      if (p.errorBudgetPercent < 0) fail(path, key, "must be >= 0");
      if (p.errorBudgetPercent > 100) fail(path, key, "must be <= 100");
    } else if (key == "lights") {
      if (!value.is_number_integer()) fail(path, key, "expected an integer");
      p.lights = value.get<int>();
      if (p.lights < 1 || p.lights > 8) fail(path, key, "must be in 1..8");
    } else if (key == "surface_larger_than_sample") {
      if (!value.is_boolean()) fail(path, key, "expected true or false");
      p.surfaceLargerThanSample = value.get<bool>();
    } else if (key == "synthesis_size") {
      if (!value.is_array() || value.size() != 2 || !value[0].is_number_integer() ||
          !value[1].is_number_integer() || value[0].get<long>() < 1 || value[1].get<long>() < 1 ||
          value[0].get<long>() > 16384 || value[1].get<long>() > 16384)
        fail(path, key, "expected [width, height], integers in 1..16384 (finest-level texels)");
      p.synthesisWidth = value[0].get<int>();
      p.synthesisHeight = value[1].get<int>();
    } else if (key == "synthesis_seed") {
      if (!value.is_number_unsigned()) fail(path, key, "expected a non-negative integer");
      p.synthesisSeed = value.get<std::uint64_t>();
    } else if (key == "precision") {
      const std::string s = value.is_string() ? value.get<std::string>() : "";
      if (s == "half")
        p.precision = Precision::Half;
      else if (s == "float")
        p.precision = Precision::Float;
      else
        fail(path, key, "must be \"half\" or \"float\"");
    }
  }
  if (p.synthesisWidth > 0) {
    if (doc.contains("surface_larger_than_sample") && !p.surfaceLargerThanSample)
      fail(path, "synthesis_size", "needs surface_larger_than_sample true (or left out)");
    p.surfaceLargerThanSample = true;
  }
  return p;
}

SceneProfile parseSceneProfile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the scene profile");
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path + ": not JSON (byte " + std::to_string(e.byte) + ")");
  }
  return parseSceneProfile(doc, path);
}

nlohmann::json toJson(const SceneProfile& p) {
  return {{"max_texel_density", p.maxTexelDensity},
          {"error_budget_percent", p.errorBudgetPercent},
          {"lights", p.lights},
          {"surface_larger_than_sample", p.surfaceLargerThanSample},
          {"synthesis_size", {p.synthesisWidth, p.synthesisHeight}},
          {"synthesis_seed", p.synthesisSeed},
          {"precision", toString(p.precision)}};
}

const char* toString(Precision precision) {
  return precision == Precision::Half ? "half" : "float";
}

}  // namespace lobe::exports
