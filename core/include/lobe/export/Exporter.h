#pragma once
// `lobe export` as a library (docs/EXPORT.md; the CLI and the GUI's export dialog
// call it): parameter texture arrays as OpenEXR files with every mip, a JSON
// manifest, the reconstruction shader in GLSL and HLSL, and per preset a glTF scene
// or an engine's layout, README and shader. A scene profile leaves out what the
// scene does not need. Nothing is printed here: the report says what was done.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "lobe/export/ExportModel.h"
#include "lobe/export/PbrFallback.h"
#include "lobe/export/SceneProfile.h"
#include "lobe/export/ShaderGenerator.h"

namespace lobe {
struct Project;
}

namespace lobe::exports {

enum class Preset { Exr, Gltf, Unity, Unreal, Godot };
const char* toString(Preset p);
Preset parsePreset(const std::string& name);  // throws InputError naming the preset

struct ExportOptions {
  Preset preset = Preset::Exr;
  std::optional<SceneProfile> scene;  // none: the full export
  std::string outputDir;
  // The measured BTF to refit against and to measure SE ratios on: a CLI INPUT
  // spec; empty: the project's own input reference; "none": the model only.
  std::string input;
  ShaderSourceReader shaderSource;  // required (gpu::embeddedShaderSource)
};

struct ExportReport {
  nlohmann::json json;             // also written as export_report.json
  std::vector<std::string> files;  // written, relative to outputDir
  std::vector<std::string> warnings;
};

// Throws InputError (bad options, profile or project; exit 2) or WorkError (the
// output cannot be written; exit 1), each one line naming the file.
ExportReport exportProject(const Project& project, const ExportOptions& options);

// The PBR fallback an export of `project` writes (fitted against options.input as
// exportProject does: the measured BTF where there is one that matches, else the model).
PbrFallback projectFallback(const Project& project, const ExportOptions& options);

// A few lines for a terminal: what was left out and what it cost.
std::string summary(const ExportReport& report);

}  // namespace lobe::exports
