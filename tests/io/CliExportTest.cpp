// `lobe export` (docs/CLI.md, docs/EXPORT.md) on a real fit: the exr preset's manifest
// and mipmapped OpenEXR arrays, a scene profile that folds the fixed alphas and
// reports its cost, the glTF scene against the glTF rules for extensions and the
// extension's own JSON schema (resources/schema), the engine presets' files, and the
// exit codes and one-line messages of bad profiles and bad usage. The shaders are
// compiled by ExportCompileTest.cpp, the glTF validated by ExportValidatorTest.cpp.

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "CliRun.h"

namespace {

namespace fs = std::filesystem;
using lobe::testing::CliResult;
using lobe::testing::slurp;
using nlohmann::json;

const fs::path kSchema =
    fs::path(__FILE__).parent_path() / "../../resources/schema/LOBE_srbf_material.schema.json";

// One fit with fixed alphas (4 x 4 texels, J = 2, one pass: a few seconds), shared.
class CliExport : public lobe::testing::CliSuiteTest<CliExport> {
 protected:
  static void SetUpTestSuite() {
    CliSuiteTest::SetUpTestSuite();
    setup_ = lobe("fit @default:4 --lobes 2 --passes 1 --param fixed -o " + path("p.lobe"));
  }
  void SetUp() override { ASSERT_EQ(setup_.code, 0) << setup_.err; }
  static std::string profile(const std::string& name, const std::string& text) {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  static json readJson(const std::string& p) { return json::parse(slurp(p)); }
  static inline CliResult setup_;
};

bool oneLine(const std::string& s) {
  return !s.empty() && s.find('\n') == s.size() - 1;
}

TEST_F(CliExport, ExrPresetWritesTheManifestAndEveryMipOfTheArrays) {
  const CliResult r = lobe("export " + path("p.lobe") + " --preset exr -o " + path("exr"));
  ASSERT_EQ(r.code, 0) << r.err;
  const json m = readJson(path("exr/manifest.json"));
  EXPECT_EQ(m["lobes"], 2);
  EXPECT_EQ(m["variates"], 3);
  EXPECT_EQ(m["parameters"].size(), std::size_t(3 * 2 + 3 * 2 * 3 + 2 * 3 + 2 * 3));
  EXPECT_TRUE(m["cosine_included"].get<bool>());
  for (const char* k : {"direction_convention", "units", "value_ranges", "layout", "mips"})
    EXPECT_TRUE(m.contains(k)) << k;
  EXPECT_EQ(m["mips"].size(), 3u);  // 4x4, 2x2, 1x1
  for (const char* category : {"coefficients", "centres", "alphas"}) {
    const json& a = m["textures"][category];
    const std::string file = path("exr/" + a["files"][0].get<std::string>());
    auto in = OIIO::ImageInput::open(file);
    ASSERT_TRUE(in) << file;
    int mips = 0;
    while (in->seek_subimage(0, mips)) ++mips;
    EXPECT_EQ(mips, 3) << file;
    in->seek_subimage(0, 0);
    const auto& names = in->spec().channelnames;
    EXPECT_EQ(in->spec().format, OIIO::TypeDesc::HALF);
    for (const auto& n : a["channels"])
      EXPECT_NE(std::find(names.begin(), names.end(), n.get<std::string>()), names.end()) << n;
  }
  EXPECT_NE(m["textures"]["centres"]["channels"][0].get<std::string>().find("lobe0.centre0.X"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(path("exr/shaders/lobe_srbf.glsl")));
  EXPECT_TRUE(fs::exists(path("exr/shaders/lobe_srbf.hlsl")));
  // The PBR fallback: listed, written, and measured against the input.
  ASSERT_EQ(m["fallback"]["files"].size(), 3u);
  for (const auto& f : m["fallback"]["files"])
    EXPECT_TRUE(fs::exists(path("exr/" + f.get<std::string>()))) << f;
  const json rep = readJson(path("exr/export_report.json"));
  EXPECT_EQ(rep["fallback"]["se_reference"], "input");
  EXPECT_GT(rep["fallback"]["se_ratio_percent"].get<double>(), 0.0);
  EXPECT_LT(rep["fallback"]["se_ratio_percent"].get<double>(), 100.0);
}

TEST_F(CliExport, SceneProfileFoldsFixedAlphasAndReportsWhatItCost) {
  const std::string scene = profile("scene.json", R"({"error_budget_percent": 1.0, "lights": 2})");
  const CliResult r =
      lobe("export " + path("p.lobe") + " --preset exr --scene " + scene + " -o " + path("pruned"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("left out:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SE ratio vs input"), std::string::npos) << r.out;
  const json rep = readJson(path("pruned/export_report.json"));
  // --param fixed: halfway, light and view, compiled into the shader.
  EXPECT_EQ(rep["left_out"]["folded_alphas"].size(), 3u);
  EXPECT_LT(rep["bytes_after"].get<double>(), rep["bytes_before"].get<double>());
  EXPECT_LE(rep["se_vs_full_percent_max_level"].get<double>(), 1.0);
  EXPECT_EQ(rep["se_reference"], "input");
  const double before = rep["se_ratio_percent_before"], after = rep["se_ratio_percent_after"];
  EXPECT_GT(before, 0.0);
  EXPECT_GT(after, 0.0);
  const json m = readJson(path("pruned/manifest.json"));
  EXPECT_FALSE(m["textures"].contains("alphas"));
  const std::string glsl = slurp(path("pruned/shaders/lobe_srbf.glsl"));
  EXPECT_NE(glsl.find("#define LOBE_HAS_ALPHAS 0"), std::string::npos);
  EXPECT_NE(glsl.find("#define LOBE_MAX_LIGHTS 2"), std::string::npos);
}

// ---- a validator for the subset of JSON Schema the extension's schema uses ----

void validate(const json& v, const json& schema, const std::string& where,
              std::vector<std::string>& errors) {
  auto fail = [&](const std::string& what) { errors.push_back(where + ": " + what); };
  if (schema.contains("type")) {
    const std::string t = schema["type"];
    const bool ok = (t == "object" && v.is_object()) || (t == "array" && v.is_array()) ||
                    (t == "string" && v.is_string()) || (t == "integer" && v.is_number_integer()) ||
                    (t == "number" && v.is_number()) || (t == "boolean" && v.is_boolean());
    if (!ok) return fail("expected " + t);
  }
  if (schema.contains("enum") &&
      std::find(schema["enum"].begin(), schema["enum"].end(), v) == schema["enum"].end())
    fail("not one of " + schema["enum"].dump());
  if (schema.contains("minimum") && v.is_number() &&
      v.get<double>() < schema["minimum"].get<double>())
    fail("below the minimum");
  if (schema.contains("minLength") && v.is_string() &&
      v.get<std::string>().size() < schema["minLength"].get<std::size_t>())
    fail("too short");
  if (schema.contains("minItems") && v.is_array() &&
      v.size() < schema["minItems"].get<std::size_t>())
    fail("too few items");
  if (schema.contains("items") && v.is_array())
    for (std::size_t i = 0; i < v.size(); ++i)
      validate(v[i], schema["items"], where + "[" + std::to_string(i) + "]", errors);
  if (v.is_object()) {
    for (const auto& k : schema.value("required", json::array()))
      if (!v.contains(k.get<std::string>())) fail("missing " + k.get<std::string>());
    const json props = schema.value("properties", json::object());
    for (const auto& [k, item] : v.items()) {
      if (props.contains(k))
        validate(item, props[k], where + "." + k, errors);
      else if (schema.contains("additionalProperties") && schema["additionalProperties"] == false)
        fail("unexpected property " + k);
    }
  }
}

TEST(SchemaValidator, RejectsWhatTheSchemaForbids) {
  const json schema = json::parse(slurp(kSchema));
  std::vector<std::string> errors;
  validate(json{{"manifest", ""}, {"lobes", 0}, {"typo", 1}}, schema, "ext", errors);
  // minLength, minimum, the unexpected key and five missing required keys.
  EXPECT_GE(errors.size(), 8u);
}

TEST_F(CliExport, GltfSceneFollowsTheGltfRulesAndTheExtensionSchema) {
  const CliResult r = lobe("export " + path("p.lobe") + " --preset gltf -o " + path("gltf"));
  ASSERT_EQ(r.code, 0) << r.err;
  const json g = readJson(path("gltf/scene.gltf"));
  EXPECT_EQ(g["asset"]["version"], "2.0");
  // glTF 2.0 section 3.12: every extension used anywhere is listed in extensionsUsed,
  // and extensionsRequired is a subset of it.
  std::set<std::string> used;
  std::function<void(const json&)> collect = [&](const json& j) {
    if (j.is_object()) {
      if (j.contains("extensions"))
        for (const auto& [name, _] : j["extensions"].items()) used.insert(name);
      for (const auto& [_, v] : j.items()) collect(v);
    } else if (j.is_array()) {
      for (const auto& v : j) collect(v);
    }
  };
  collect(g);
  const auto listed = g["extensionsUsed"].get<std::set<std::string>>();
  EXPECT_EQ(used, listed);
  EXPECT_EQ(used.count("LOBE_srbf_material"), 1u);
  for (const auto& e : g.value("extensionsRequired", json::array()))
    EXPECT_EQ(listed.count(e.get<std::string>()), 1u);
  // References stay in range; buffer views fit the buffer; accessors fit their views.
  const auto& views = g["bufferViews"];
  const std::size_t bufferLength = g["buffers"][0]["byteLength"];
  const std::string uri = g["buffers"][0]["uri"];
  EXPECT_EQ(uri.rfind("data:application/octet-stream;base64,", 0), 0u);
  EXPECT_EQ((uri.size() - 37) / 4 * 3 - std::count(uri.end() - 2, uri.end(), '='), bufferLength);
  for (const auto& v : views)
    EXPECT_LE(v["byteOffset"].get<std::size_t>() + v["byteLength"].get<std::size_t>(),
              bufferLength);
  const std::map<std::string, int> components = {
      {"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}};
  for (const auto& a : g["accessors"]) {
    const auto& v = views[a["bufferView"].get<std::size_t>()];
    const int bytes = a["componentType"] == 5126 ? 4 : 2;
    EXPECT_LE(a["count"].get<std::size_t>() * std::size_t(components.at(a["type"]) * bytes),
              v["byteLength"].get<std::size_t>());
  }
  const auto& prim = g["meshes"][0]["primitives"][0];
  EXPECT_TRUE(g["accessors"][prim["attributes"]["POSITION"].get<std::size_t>()].contains("min"));
  EXPECT_LT(prim["material"].get<std::size_t>(), g["materials"].size());
  // The extension object against its schema, and the files it names exist.
  const json ext = g["materials"][0]["extensions"]["LOBE_srbf_material"];
  std::vector<std::string> errors;
  validate(ext, json::parse(slurp(kSchema)), "LOBE_srbf_material", errors);
  EXPECT_TRUE(errors.empty()) << errors.front();
  EXPECT_TRUE(fs::exists(path("gltf/" + ext["manifest"].get<std::string>())));
  for (const auto& a : ext["textureArrays"])
    for (const auto& f : a["uris"])
      EXPECT_TRUE(fs::exists(path("gltf/" + f.get<std::string>()))) << f;
  EXPECT_TRUE(fs::exists(path("gltf/" + ext["shaders"]["hlsl"].get<std::string>())));
}

TEST_F(CliExport, EnginePresetsWriteTheirLayoutReadmeAndShader) {
  const std::string scene = profile("engines.json", R"({"error_budget_percent": 0.5})");
  const std::vector<std::pair<std::string, std::string>> presets = {
      {"unity", "shaders/LobeSrbf.hlsl"},
      {"unreal", "shaders/LobeSrbf.ush"},
      {"godot", "shaders/lobe_srbf.gdshader"}};
  for (const auto& [preset, shader] : presets) {
    const std::string out = path(preset);
    const CliResult r = lobe("export " + path("p.lobe") + " --preset " + preset + " --scene " +
                             scene + " -o " + out);
    ASSERT_EQ(r.code, 0) << preset << ": " << r.err;
    EXPECT_TRUE(fs::exists(out + "/README.md")) << preset;
    EXPECT_TRUE(fs::exists(out + "/" + shader)) << preset;
    const std::string readme = slurp(out + "/README.md");
    EXPECT_NE(readme.find(preset == "unreal"  ? "Unreal"
                          : preset == "unity" ? "Unity"
                                              : "Godot"),
              std::string::npos);
    // Filled from the templates: the preset and the layout named, no placeholder left.
    EXPECT_EQ(readme.rfind("# Lobe Studio export (" + preset + ")\n", 0), 0u) << preset;
    EXPECT_NE(readme.find(" lobes, Np = 3 variates."), std::string::npos) << preset;
    EXPECT_FALSE(std::regex_search(readme, std::regex("@[A-Z0-9_]+@"))) << preset;
    // Atlases: layers stacked, RGBA, one per category and mip.
    auto in = OIIO::ImageInput::open(out + "/" + preset + "/coefficients_mip0.exr");
    ASSERT_TRUE(in) << preset;
    EXPECT_EQ(in->spec().nchannels, 4);
    EXPECT_EQ(in->spec().width, 4);
    EXPECT_EQ(in->spec().height % 4, 0);
  }
  // The shaders themselves are compiled by ExportCompile.*.
  EXPECT_NE(slurp(path("unity/shaders/LobeSrbf.hlsl")).find("void LobeReconstruct_float("),
            std::string::npos);
  const std::string godot = slurp(path("godot/shaders/lobe_srbf.gdshader"));
  EXPECT_NE(godot.find("shader_type spatial;"), std::string::npos);
  EXPECT_NE(godot.find("sampler2DArray"), std::string::npos);
  EXPECT_NE(godot.find("void light()"), std::string::npos);
}

TEST_F(CliExport, BadProfilesExitTwoWithOneLineNamingTheFileAndKey) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {R"({"error_budget_percent": 1, "lightz": 2})", "lightz"},
      {R"({"error_budget_percent": -0.5})", "error_budget_percent"},
      // 4 x 4 texels: mips 0..2; 0.1 pixels per texel needs mip 3.
      {R"({"max_texel_density": 0.1})", "max_texel_density"}};
  int i = 0;
  for (const auto& [text, key] : bad) {
    const std::string file = profile("bad" + std::to_string(i++) + ".json", text);
    const CliResult r = lobe("export " + path("p.lobe") + " --preset exr --scene " + file + " -o " +
                             path("bad-out"));
    EXPECT_EQ(r.code, 2) << text;
    EXPECT_TRUE(oneLine(r.err)) << r.err;
    EXPECT_NE(r.err.find(file + ": " + key + ":"), std::string::npos) << r.err;
  }
}

TEST_F(CliExport, BadOutputAndUsageHaveTheirExitCodes) {
  std::ofstream(path("a-file")) << "x";
  CliResult r = lobe("export " + path("p.lobe") + " --preset exr -o " + path("a-file"));
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(oneLine(r.err)) << r.err;
  EXPECT_NE(r.err.find(path("a-file")), std::string::npos) << r.err;
  r = lobe("export " + path("p.lobe") + " --preset exr");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(oneLine(r.err)) << r.err;
  r = lobe("export " + path("p.lobe") + " --preset obj -o " + path("x"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("obj"), std::string::npos) << r.err;
  r = lobe("export " + path("missing.lobe") + " --preset exr -o " + path("x"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.lobe"), std::string::npos) << r.err;
  r = lobe("export " + path("p.lobe") + " --preset exr --scene " + path("nope.json") + " -o " +
           path("x"));
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("nope.json"), std::string::npos) << r.err;
}

}  // namespace
