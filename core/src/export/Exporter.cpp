// exportProject: the files of an export written in order (texture arrays, manifest, shaders, the
// preset's files, README, report), and the report of what was left out and what it cost.

#include "lobe/export/Exporter.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "ExportInput.h"
#include "ExportManifest.h"
#include "ExportReadme.h"
#include "ExportSynthesis.h"
#include "ExportTemplates.h"
#include "ExportTextures.h"
#include "GltfWriter.h"
#include "lobe/export/PbrFallback.h"
#include "lobe/project/Project.h"
#include "lobe/util/Error.h"

namespace lobe::exports {

namespace fs = std::filesystem;
using nlohmann::json;

const char* toString(Preset p) {
  switch (p) {
    case Preset::Exr:
      return "exr";
    case Preset::Gltf:
      return "gltf";
    case Preset::Unity:
      return "unity";
    case Preset::Unreal:
      return "unreal";
    case Preset::Godot:
      return "godot";
  }
  return "?";
}

Preset parsePreset(const std::string& name) {
  for (Preset p : {Preset::Exr, Preset::Gltf, Preset::Unity, Preset::Unreal, Preset::Godot})
    if (name == toString(p)) return p;
  throw InputError("export: --preset must be exr, gltf, unity, unreal or godot, got '" + name +
                   "'");
}

namespace {

// Writes `text` to dir/rel atomically (temporary file, then rename).
void writeText(const fs::path& dir, const std::string& rel, const std::string& text,
               std::vector<std::string>& files) {
  const fs::path path = dir / rel;
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out || !(out << text) || !out.flush()) throw WorkError(path.string() + ": cannot write");
  }
  fs::rename(tmp, path, ec);
  if (ec) throw WorkError(path.string() + ": cannot write (" + ec.message() + ")");
  files.push_back(rel);
}

}  // namespace

ExportReport exportProject(const Project& project, const ExportOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  if (options.outputDir.empty()) throw InputError("export: -o DIR is required");
  const fs::path dir = options.outputDir;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throw WorkError(dir.string() + ": exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw WorkError(dir.string() + ": cannot create the folder" +
                    (ec ? " (" + ec.message() + ")" : ""));
  const ParameterLayout L = project.settings.layout();
  if (project.width <= 0 || project.height <= 0 ||
      project.params.size() != std::size_t(project.width * project.height * L.size()))
    throw InputError("export: the project holds no fitted parameters of its size");

  ExportReport report;
  const Precision precision = options.scene ? options.scene->precision : Precision::Half;
  const ExportModel full = fullModel(L, projectMips(project), Precision::Half);
  InputPyramid input = openInputPyramid(project, options, full, report.warnings);
  const RefitTargets targets{input.sampling, input.levels};

  ExportModel model = full;
  PruneReport prune;
  if (options.scene) {
    const ExportModel base =
        precision == Precision::Half ? full : fullModel(L, projectMips(project), precision);
    model = pruneModel(base, *options.scene, targets, prune);
  }

  const int lights = options.scene ? options.scene->lights : SceneProfile{}.lights;
  const json arrays = writeTextureArrays(model, dir, report.files);
  // The standard material any viewer or engine shows without the SRBF shader.
  const PbrFallback fallback = fitPbrFallback(full, targets);
  const std::vector<std::string> fallbackFiles = writePbrTextures(fallback, dir, report.files);
  // Section 6.3's coordinate map S, where the profile asks for a larger surface.
  const std::optional<synth::CoordinateMap> synthesis = exportSynthesis(model, full, options.scene);
  const json synthesisJson = writeSynthesis(synthesis, model, dir, report.files);
  json manifest = manifestOf(model, arrays, options, L.J, lights);
  manifest["texture_synthesis"] = synthesisJson;
  manifest["fallback"] = {{"material", "glTF 2.0 metallic-roughness"},
                          {"files", fallbackFiles},
                          {"width", fallback.width},
                          {"height", fallback.height}};
  writeText(dir, "manifest.json", manifest.dump(2) + "\n", report.files);
  ShaderOptions so;
  so.maxLights = lights;
  if (synthesis) {
    so.surfaceWidth = synthesis->width;
    so.surfaceHeight = synthesis->height;
    so.synthesisMips = std::min(synthesisMipCount(*synthesis), int(model.levels.size()));
  }
  so.language = ShaderLanguage::Glsl;
  writeText(dir, "shaders/lobe_srbf.glsl", generateShader(model, so, options.shaderSource),
            report.files);
  so.language = ShaderLanguage::Hlsl;
  const std::string hlsl = generateShader(model, so, options.shaderSource);
  writeText(dir, "shaders/lobe_srbf.hlsl", hlsl, report.files);
  switch (options.preset) {
    case Preset::Exr:
      break;
    case Preset::Gltf:
      writeText(dir, "scene.gltf", gltfScene(model, arrays, fallbackFiles).dump(2) + "\n",
                report.files);
      break;
    case Preset::Unity:
      writeAtlases(model, dir, "unity", report.files);
      writeSynthesisFinest(synthesis, dir, "unity", report.files);
      writeText(dir, "unity/Editor/LobeImport.cs",
                std::string(templateText("engines/LobeImport.cs")), report.files);
      so.language = ShaderLanguage::Unity;
      writeText(dir, "shaders/LobeSrbf.hlsl", generateShader(model, so, options.shaderSource),
                report.files);
      break;
    case Preset::Unreal:
      writeAtlases(model, dir, "unreal", report.files);
      writeSynthesisFinest(synthesis, dir, "unreal", report.files);
      writeText(dir, "unreal/lobe_import.py", std::string(templateText("engines/lobe_import.py")),
                report.files);
      so.language = ShaderLanguage::Unreal;
      writeText(dir, "shaders/LobeSrbf.ush", generateShader(model, so, options.shaderSource),
                report.files);
      break;
    case Preset::Godot:
      writeAtlases(model, dir, "godot", report.files);
      writeText(dir, "godot/lobe_import.gd", std::string(templateText("engines/lobe_import.gd")),
                report.files);
      so.language = ShaderLanguage::Godot;
      writeText(dir, "shaders/lobe_srbf.gdshader", generateShader(model, so, options.shaderSource),
                report.files);
      break;
  }
  writeText(dir, "README.md", readmeText(options.preset, model, manifest), report.files);

  // What it cost: bytes and SE ratios before (the full export) and after.
  json r;
  r["preset"] = toString(options.preset);
  r["output"] = dir.string();
  r["scene_profile"] = options.scene ? toJson(*options.scene) : json(nullptr);
  r["lobes_before"] = L.J;
  r["lobes_after"] = model.layout.J;
  r["variates"] = L.Np;
  r["mips_before"] = full.levels.size();
  r["mips_after"] = model.levels.size();
  r["numbers_per_texel_before"] = full.slots.size();
  r["numbers_per_texel_after"] = model.slots.size();
  r["bytes_before"] = full.textureBytes();
  r["bytes_after"] = model.textureBytes();
  r["size_ratio"] =
      model.textureBytes() > 0 ? double(full.textureBytes()) / double(model.textureBytes()) : 0.0;
  std::uintmax_t fileBytes = 0;
  for (const std::string& f : report.files)
    if (f.rfind("textures/", 0) == 0) fileBytes += fs::file_size(dir / f, ec);
  r["bytes_exr_files_after"] = fileBytes;
  // SE ratios on the finest exported level (and that level of the full export).
  const LevelErrors e = levelErrors(model, full, 0, targets);
  r["se_vs_full_percent"] = e.seVsFullPercent;
  r["se_vs_full_percent_max_level"] = options.scene ? prune.seVsFullPercent : 0.0;
  r["error_budget_percent"] = options.scene ? options.scene->errorBudgetPercent : 0.0;
  r["se_reference"] = input.levels.empty() ? "model" : "input";
  if (!input.levels.empty()) {
    r["input"] = input.spec;
    r["se_ratio_percent_before"] = e.seFullVsInputPercent;
    r["se_ratio_percent_after"] = e.seVsInputPercent;
  } else {
    r["se_ratio_percent_before"] = nullptr;
    r["se_ratio_percent_after"] = nullptr;
  }
  r["fallback"] = {{"material", "glTF 2.0 metallic-roughness"},
                   {"files", fallbackFiles},
                   {"se_reference", fallback.reference},
                   {"se_ratio_percent", fallback.seRatioPercent},
                   {"width", fallback.width},
                   {"height", fallback.height}};
  json left = json::object();
  json dropped = json::array();
  for (int j : prune.droppedLobes)
    dropped.push_back(
        {{"lobe", j}, {"max_contribution_percent", prune.lobeContribution[std::size_t(j)]}});
  left["lobes"] = dropped;
  left["constant_maps"] = prune.constantMaps;
  left["grey_lobes"] = prune.greyLobes;
  json folded = json::array();
  for (const auto& [n, name] : prune.foldedAlphas)
    folded.push_back({{"variate", n}, {"parameterization", name}});
  left["folded_alphas"] = folded;
  left["mips"] = prune.droppedMips;
  r["left_out"] = left;
  r["tolerance_scale"] = prune.toleranceScale;
  r["refit_target"] = options.scene ? (prune.refitAgainstInput ? "input" : "model") : "none";
  r["texture_synthesis"] = manifest["texture_synthesis"];
  r["warnings"] = report.warnings;
  r["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r["version"] = LOBE_VERSION;
  report.json = r;
  report.files.push_back("export_report.json");
  r["files"] = report.files;
  report.json = r;
  writeText(dir, "export_report.json", r.dump(2) + "\n", report.files);
  report.files.pop_back();  // listed once
  return report;
}

PbrFallback projectFallback(const Project& project, const ExportOptions& options) {
  const ParameterLayout L = project.settings.layout();
  const ExportModel full = fullModel(L, projectMips(project), Precision::Half);
  std::vector<std::string> warnings;
  InputPyramid input = openInputPyramid(project, options, full, warnings);
  return fitPbrFallback(full, RefitTargets{input.sampling, input.levels});
}

std::string summary(const ExportReport& report) {
  const json& r = report.json;
  char buf[512];
  std::string s;
  std::snprintf(buf, sizeof buf, "export %s -> %s: %d files\n",
                r["preset"].get<std::string>().c_str(), r["output"].get<std::string>().c_str(),
                int(report.files.size()));
  s += buf;
  std::snprintf(buf, sizeof buf, "  lobes %d -> %d, mips %d -> %d, numbers per texel %d -> %d\n",
                r["lobes_before"].get<int>(), r["lobes_after"].get<int>(),
                r["mips_before"].get<int>(), r["mips_after"].get<int>(),
                r["numbers_per_texel_before"].get<int>(), r["numbers_per_texel_after"].get<int>());
  s += buf;
  std::snprintf(buf, sizeof buf, "  texture bytes %zu -> %zu (%.2fx smaller)\n",
                r["bytes_before"].get<std::size_t>(), r["bytes_after"].get<std::size_t>(),
                r["size_ratio"].get<double>());
  s += buf;
  const json& left = r["left_out"];
  std::snprintf(
      buf, sizeof buf,
      "  left out: %d lobes, %d constant maps, %d grey lobes, %d folded alphas, %d mips\n",
      int(left["lobes"].size()), int(left["constant_maps"].size()), int(left["grey_lobes"].size()),
      int(left["folded_alphas"].size()), int(left["mips"].size()));
  s += buf;
  if (r["se_ratio_percent_before"].is_number())
    std::snprintf(
        buf, sizeof buf,
        "  SE ratio vs input %.4f%% -> %.4f%%; vs the full export %.4f%% (budget %.4f%%)\n",
        r["se_ratio_percent_before"].get<double>(), r["se_ratio_percent_after"].get<double>(),
        r["se_vs_full_percent_max_level"].get<double>(), r["error_budget_percent"].get<double>());
  else
    std::snprintf(
        buf, sizeof buf,
        "  SE ratio vs the full export %.4f%% (budget %.4f%%); no input to compare with\n",
        r["se_vs_full_percent_max_level"].get<double>(), r["error_budget_percent"].get<double>());
  s += buf;
  std::snprintf(buf, sizeof buf, "  PBR fallback SE ratio vs %s %.4f%%\n",
                r["fallback"]["se_reference"].get<std::string>().c_str(),
                r["fallback"]["se_ratio_percent"].get<double>());
  s += buf;
  return s;
}

}  // namespace lobe::exports
