#include "ExportReadme.h"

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

std::string readmeText(Preset preset, const ExportModel& m, const nlohmann::json& arrays) {
  std::string textureArrays;
  for (const auto& [category, a] : arrays.items())
    textureArrays += "- " + category + ": " + std::to_string(a["layers"].size()) + " layers\n";
  return fillTemplate(templateText("README.md.in"), {{"PRESET", toString(preset)},
                                                     {"LOBES", std::to_string(m.layout.J)},
                                                     {"VARIATES", std::to_string(m.layout.Np)},
                                                     {"TEXTURE_ARRAYS", textureArrays},
                                                     {"PRESET_SECTION", presetSection(preset)}});
}

}  // namespace lobe::exports
