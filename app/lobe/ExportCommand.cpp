// `lobe export PROJECT --preset exr|gltf|unity|unreal|godot [--scene SCENE.json] -o DIR
//   [--input INPUT|none] [--json]`
//
// Writes the parameter texture arrays, manifest, shaders and the preset's files
// (core/export/Exporter.h does the work; docs/EXPORT.md describes the output), then
// prints what the scene profile left out and what it cost (--json: the report).

#include "ExportCommand.h"
#include "CliArgs.h"

#include <cstdio>
#include <string>

#include "lobe/export/Exporter.h"
#include "lobe/gpu/ExportShaderSource.h"
#include "lobe/project/Project.h"
#include "lobe/util/Error.h"
#include "lobe/util/Log.h"

namespace lobe::cli {

int cmdExport(int argc, char** argv) {
  const Args a(argc, argv, 2, *findCommand("export"), "export: ");
  const std::string path = a.onlyPositional("PROJECT");
  if (!a.has("--preset"))
    throw InputError("export: --preset exr|gltf|unity|unreal|godot is required");
  if (!a.has("-o")) throw InputError("export: -o DIR is required");
  exports::ExportOptions options;
  options.preset = exports::parsePreset(a.get("--preset"));
  options.outputDir = a.get("-o");
  options.input = a.get("--input", "");
  options.shaderSource = [](std::string_view p) { return gpu::embeddedShaderSource(p); };
  // The profile is read before the project, so a bad profile fails fast.
  if (a.has("--scene")) options.scene = exports::parseSceneProfile(a.get("--scene"));
  const Project project = loadProject(path);
  const exports::ExportReport report = exports::exportProject(project, options);
  for (const std::string& w : report.warnings) log::warning("export: " + w);
  if (a.has("--json"))
    std::printf("%s\n", report.json.dump(2).c_str());
  else
    std::fputs(exports::summary(report).c_str(), stdout);
  return 0;
}

}  // namespace lobe::cli
