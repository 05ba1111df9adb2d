#include "ExportReadme.h"

#include <cstdio>

#include "ExportTemplates.h"

namespace lobe::exports {

namespace {

std::string presetSection(Preset preset) {
  switch (preset) {
    case Preset::Exr:
      return std::string(templateText("files.md.in"));
    case Preset::Gltf:
      return std::string(templateText("files.md.in")) +
             std::string(templateText("gltf-scene.md.in"));
    case Preset::Unity:
      return std::string(templateText("unity.md.in"));
    case Preset::Unreal:
      return std::string(templateText("unreal.md.in"));
    case Preset::Godot:
      return std::string(templateText("godot.md.in"));
  }
  return "";
}

}  // namespace

std::string readmeText(Preset preset, const ExportModel& m, const nlohmann::json& manifest) {
  std::string textureArrays;
  for (const auto& [category, a] : manifest["textures"].items())
    textureArrays += "- " + category + ": " + std::to_string(a["layers"].size()) + " layers\n";
  std::string ranges;
  for (const auto& [name, r] : manifest["value_ranges"].items()) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "%s%s %.4g to %.4g", ranges.empty() ? "" : ", ", name.c_str(),
                  r[0].get<double>(), r[1].get<double>());
    ranges += buf;
  }
  return fillTemplate(templateText("README.md.in"), {{"PRESET", toString(preset)},
                                                     {"LOBES", std::to_string(m.layout.J)},
                                                     {"VARIATES", std::to_string(m.layout.Np)},
                                                     {"TEXTURE_ARRAYS", textureArrays},
                                                     {"PRECISION", toString(m.precision)},
                                                     {"VALUE_RANGES", ranges},
                                                     {"LIGHTS", manifest["lights"].dump()},
                                                     {"PRESET_SECTION", presetSection(preset)}});
}

}  // namespace lobe::exports
