// Every shader `lobe export` writes, compiled by real compilers inside the wrapper its
// README prescribes (docs/EXPORT.md, "Compiled here"): glslangValidator for GLSL 4.30
// core, GLSL ES 3.00 and Vulkan GLSL 4.50, and through its HLSL front end for the
// generic HLSL, Unity's Shader Graph Custom Function (inside Shader Graph's generated
// function, against a stub of the Unity names it uses) and Unreal's Custom node (the
// README's Code inside the node's generated function); the Godot shader inside an
// emulation of Godot's GLSL wrapper. spirv-val checks every SPIR-V module. Every
// preset, full and with two scene profiles (fewer lights, folded alphas, constants).

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "CliRun.h"
#include "ExportTools.h"

namespace {

namespace fs = std::filesystem;
using lobe::testing::CliResult;
using lobe::testing::runTool;
using lobe::testing::slurp;
using lobe::testing::ToolResult;

const std::vector<std::string> kPresets = {"exr", "gltf", "unity", "unreal", "godot"};
// Full, then two profiles: 2 lights and a budget that folds the fixed alphas; a
// coarser density with a budget large enough for constants and grey lobes.
const std::vector<std::pair<std::string, std::string>> kProfiles = {
    {"full", ""},
    {"lights2", R"({"error_budget_percent": 0.5, "lights": 2})"},
    {"coarse", R"({"error_budget_percent": 5, "max_texel_density": 0.5})"},
    {"synthesis", R"({"surface_larger_than_sample": true, "lights": 2})"}};

class ExportCompile : public lobe::testing::CliSuiteTest<ExportCompile> {
 protected:
  static void SetUpTestSuite() {
    CliSuiteTest::SetUpTestSuite();
    setup_ = lobe("fit @default:4 --lobes 2 --passes 1 --param fixed -o " + path("p.lobe"));
    if (setup_.code != 0) return;
    for (const auto& [name, text] : kProfiles) {
      std::string scene;
      if (!text.empty()) {
        scene = " --scene " + path(name + ".json");
        std::ofstream(path(name + ".json")) << text;
      }
      for (const std::string& preset : kPresets) {
        const CliResult r = lobe("export " + path("p.lobe") + " --preset " + preset + scene +
                                 " -o " + path(preset + "-" + name));
        if (r.code != 0) exportErrors_ += preset + "-" + name + ": " + r.err;
      }
    }
  }
  void SetUp() override {
    ASSERT_EQ(setup_.code, 0) << setup_.err;
    ASSERT_TRUE(exportErrors_.empty()) << exportErrors_;
  }

  static fs::path dirOf(const std::string& preset, const std::string& profile) {
    return path(preset + "-" + profile);
  }

  // glslangValidator ARGS FILE, then spirv-val on SPV when it is not empty: both must
  // succeed (the log of the one that failed is the message).
  static void compile(const std::string& args, const fs::path& file, const fs::path& spv = {}) {
    const ToolResult c = runTool(LOBE_GLSLANG_VALIDATOR, args + " " + file.string());
    ASSERT_EQ(c.code, 0) << file << "\n" << c.output;
    if (spv.empty()) return;
    const ToolResult v = runTool(LOBE_SPIRV_VAL, spv.string());
    ASSERT_EQ(v.code, 0) << spv << "\n" << v.output;
  }

  static inline CliResult setup_;
  static inline std::string exportErrors_;
};

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

bool has(const std::string& shader, const char* array) {
  return shader.find(std::string("#define LOBE_HAS_") + array + " 1") != std::string::npos;
}

bool readsThroughSynthesis(const std::string& shader) {
  return shader.find("#define LOBE_SYNTHESIS 1") != std::string::npos;
}

// The README's fenced ```LANG block that follows `marker`.
std::string readmeBlock(const std::string& readme, const std::string& marker,
                        const std::string& lang) {
  const std::size_t at = readme.find(marker);
  if (at == std::string::npos) return "";
  const std::size_t open = readme.find("```" + lang + "\n", at);
  if (open == std::string::npos) return "";
  const std::size_t begin = open + lang.size() + 4;
  return readme.substr(begin, readme.find("```", begin) - begin);
}

// Fragment-shader mains that call both entry points, as README.md's GLSL recipe says:
// the includer's #version first, then the generated file.
std::string glslMain(const std::string& variant) {
  if (variant == "vulkan")
    return R"(
layout(location = 0) in vec2 uvIn;
layout(location = 0) out vec4 colour;
layout(set = 1, binding = 0) uniform LobeLights {
  vec3 viewDir;
  vec3 lightDirs[LOBE_MAX_LIGHTS];
  vec3 irradiance[LOBE_MAX_LIGHTS];
  int lightCount;
} lights;
void main() {
  colour = vec4(lobeReconstruct(uvIn, lights.lightDirs[0], lights.viewDir) +
                lobeRadiance(uvIn, lights.viewDir, lights.lightDirs, lights.irradiance,
                             lights.lightCount), 1.0);
}
)";
  return std::string(variant == "es" ? "in vec2 uvIn;\nout vec4 colour;\n"
                                     : "layout(location = 0) in vec2 uvIn;\n"
                                       "layout(location = 0) out vec4 colour;\n") +
         R"(uniform vec3 viewDir;
uniform vec3 lightDirs[LOBE_MAX_LIGHTS];
uniform vec3 irradiance[LOBE_MAX_LIGHTS];
uniform int lightCount;
void main() {
  colour = vec4(lobeReconstruct(uvIn, lightDirs[0], viewDir) +
                lobeRadiance(uvIn, viewDir, lightDirs, irradiance, lightCount), 1.0);
}
)";
}

TEST_F(ExportCompile, GlslCompilesAsCoreEsAndVulkan) {
  for (const std::string& preset : kPresets)
    for (const auto& [profile, _] : kProfiles) {
      SCOPED_TRACE(preset + "-" + profile);
      const fs::path dir = dirOf(preset, profile);
      const std::string glsl = slurp(dir / "shaders/lobe_srbf.glsl");
      ASSERT_FALSE(glsl.empty());
      const std::string readme = slurp(dir / "README.md");
      for (const char* version : {"#version 430 core", "#version 300 es", "#version 450"})
        ASSERT_NE(readme.find(version), std::string::npos) << version;
      write(dir / "core.frag", "#version 430 core\n" + glsl + glslMain("core"));
      compile("-S frag", dir / "core.frag");
      write(dir / "es.frag", "#version 300 es\n" + glsl + glslMain("es"));
      compile("-S frag", dir / "es.frag");
      write(dir / "vulkan.frag", "#version 450\n" + glsl + glslMain("vulkan"));
      compile("-V -S frag -o " + (dir / "vulkan.spv").string(), dir / "vulkan.frag",
              dir / "vulkan.spv");
    }
}

TEST_F(ExportCompile, HlslCompilesThroughGlslangsHlslFrontEnd) {
  for (const std::string& preset : kPresets)
    for (const auto& [profile, _] : kProfiles) {
      SCOPED_TRACE(preset + "-" + profile);
      const fs::path dir = dirOf(preset, profile);
      write(dir / "shaders/generic.hlsl", R"(#include "lobe_srbf.hlsl"
cbuffer LobeLights {
  float3 viewDir;
  float3 lightDirs[LOBE_MAX_LIGHTS];
  float3 irradiance[LOBE_MAX_LIGHTS];
  int lightCount;
};
float4 main(float2 uv : TEXCOORD0) : SV_Target {
  return float4(lobeReconstruct(uv, lightDirs[0], viewDir) +
                lobeRadiance(uv, viewDir, lightDirs, irradiance, lightCount), 1.0);
}
)");
      compile("-D -e main -S frag -V -o " + (dir / "generic.spv").string(),
              dir / "shaders/generic.hlsl", dir / "generic.spv");
    }
}

// Shader Graph's generated code around a Custom Function node of Type File: the Core
// RP names it uses (a stub of com.unity.render-pipelines.core's Texture.hlsl and the
// D3D11 macros), the Blackboard properties of the README, the #include of the file
// and the graph function's call of LobeReconstruct_float; with section 6.3's S, its
// Texture 2D property and input too.
std::string unityWrapper(bool synthesis) {
  const std::string s = synthesis ? "1" : "0";
  return "#define LOBE_WRAPPER_SYNTHESIS " + s + "\n" +
         R"(#define TEXTURE2D(name) Texture2D name
#define TEXTURE2D_ARRAY(name) Texture2DArray name
#define SAMPLER(name) SamplerState name
#define SAMPLE_TEXTURE2D_ARRAY(tex, s, coord, index) tex.Sample(s, float3(coord, index))
#define LOAD_TEXTURE2D_LOD(tex, coord, lod) tex.Load(int3(coord, lod))
#define LOAD_TEXTURE2D_ARRAY_LOD(tex, coord, index, lod) tex.Load(int4(coord, index, lod))
struct UnityTexture2D {
  TEXTURE2D(tex);
  SAMPLER(samplerstate);
};
struct UnityTexture2DArray {
  TEXTURE2D_ARRAY(tex);
  SAMPLER(samplerstate);
};
UnityTexture2D UnityBuildTexture2DStructInternal(Texture2D tex, SamplerState s) {
  UnityTexture2D result;
  result.tex = tex;
  result.samplerstate = s;
  return result;
}
UnityTexture2DArray UnityBuildTexture2DArrayStructInternal(Texture2DArray tex, SamplerState s) {
  UnityTexture2DArray result;
  result.tex = tex;
  result.samplerstate = s;
  return result;
}
#define UnityBuildTexture2DStruct(n) UnityBuildTexture2DStructInternal(n, sampler##n)
#define UnityBuildTexture2DArrayStruct(n) UnityBuildTexture2DArrayStructInternal(n, sampler##n)

TEXTURE2D_ARRAY(lobeCoefficients);
SAMPLER(samplerlobeCoefficients);
TEXTURE2D_ARRAY(lobeCentres);
SAMPLER(samplerlobeCentres);
TEXTURE2D_ARRAY(lobeAlphas);
SAMPLER(samplerlobeAlphas);
#if LOBE_WRAPPER_SYNTHESIS
TEXTURE2D(lobeSynthesis);
SAMPLER(samplerlobeSynthesis);
#endif

#include "LobeSrbf.hlsl"

void SG_LobeGraph(float2 uv, float3 l, float3 v, out float3 Out) {
  float3 rho;
  LobeReconstruct_float(uv, l, v, UnityBuildTexture2DArrayStruct(lobeCoefficients),
                        UnityBuildTexture2DArrayStruct(lobeCentres),
                        UnityBuildTexture2DArrayStruct(lobeAlphas),
#if LOBE_WRAPPER_SYNTHESIS
                        UnityBuildTexture2DStruct(lobeSynthesis),
#endif
                        rho);
  Out = rho;
}

float4 main(float2 uv : TEXCOORD0, float3 l : TEXCOORD1, float3 v : TEXCOORD2) : SV_Target {
  float3 rho;
  SG_LobeGraph(uv, l, v, rho);
  return float4(rho, 1.0);
}
)";
}

TEST_F(ExportCompile, UnityCustomFunctionCompilesInsideShaderGraphsWrapper) {
  for (const auto& [profile, _] : kProfiles) {
    SCOPED_TRACE(profile);
    const fs::path dir = dirOf("unity", profile);
    const std::string readme = slurp(dir / "README.md");
    // The wrapper's names are the README's.
    for (const char* name : {"LobeReconstruct", "lobeCoefficients", "lobeCentres", "lobeAlphas",
                             "Texture 2D Array", "Type File"})
      EXPECT_NE(readme.find(name), std::string::npos) << name;
    const bool synthesis = readsThroughSynthesis(slurp(dir / "shaders/LobeSrbf.hlsl"));
    EXPECT_EQ(synthesis, profile == "synthesis");
    if (synthesis) EXPECT_NE(readme.find("`lobeSynthesis` (Texture 2D)"), std::string::npos);
    write(dir / "shaders/shader_graph.hlsl", unityWrapper(synthesis));
    compile("-D -e main -S frag -V -o " + (dir / "unity.spv").string(),
            dir / "shaders/shader_graph.hlsl", dir / "unity.spv");
  }
}

// The function Unreal's material translator generates for a Custom node: the
// include at file scope, the node's inputs as parameters (a texture object input N
// as `Texture2DArray N, SamplerState NSampler`; section 6.3's S as `Texture2D
// lobeSynthesis, SamplerState lobeSynthesisSampler`), the Code as its body.
std::string unrealWrapper(const std::string& ush, const std::string& code) {
  std::string params, args, globals;
  int k = 0;
  for (const char* name : {"Coefficients", "Centres", "Alphas"}) {
    std::string upper = name;
    for (char& c : upper) c = char(std::toupper(c));
    if (!has(ush, upper.c_str())) continue;
    const std::string n = std::string("lobe") + name,
                      g = "Material_Texture2DArray_" + std::to_string(k++);
    params += ", Texture2DArray " + n + ", SamplerState " + n + "Sampler";
    args += ", " + g + ", " + g + "Sampler";
    globals += "Texture2DArray " + g + ";\nSamplerState " + g + "Sampler;\n";
  }
  if (readsThroughSynthesis(ush)) {
    params += ", Texture2D lobeSynthesis, SamplerState lobeSynthesisSampler";
    args += ", Material_Texture2D_0, Material_Texture2D_0Sampler";
    globals += "Texture2D Material_Texture2D_0;\nSamplerState Material_Texture2D_0Sampler;\n";
  }
  return R"(#define MaterialFloat float
#define MaterialFloat2 float2
#define MaterialFloat3 float3
#define MaterialFloat4 float4
struct FMaterialPixelParameters { float2 TexCoords[1]; float3 CameraVector; };
#include "LobeSrbf.ush"

MaterialFloat3 CustomExpression0(FMaterialPixelParameters Parameters, MaterialFloat2 uv, MaterialFloat3 l, MaterialFloat3 v)" +
         params + ")\n{\n" + code + "}\n\n" + globals +
         R"(float4 main(float2 uv : TEXCOORD0, float3 l : TEXCOORD1, float3 v : TEXCOORD2) : SV_Target {
  FMaterialPixelParameters Parameters;
  Parameters.TexCoords[0] = uv;
  Parameters.CameraVector = v;
  return float4(CustomExpression0(Parameters, uv, l, v)" +
         args + "), 1.0);\n}\n";
}

TEST_F(ExportCompile, UnrealIncludeCompilesInsideTheCustomNodesFunction) {
  for (const auto& [profile, _] : kProfiles) {
    SCOPED_TRACE(profile);
    const fs::path dir = dirOf("unreal", profile);
    const std::string code = readmeBlock(slurp(dir / "README.md"), "Code:", "hlsl");
    ASSERT_NE(code.find("LOBE_FETCH_TEXEL(uv)"), std::string::npos) << code;
    const std::string ush = slurp(dir / "shaders/LobeSrbf.ush");
    EXPECT_EQ(readsThroughSynthesis(ush), profile == "synthesis");
    if (profile == "synthesis")
      EXPECT_NE(slurp(dir / "README.md").find("Texture Object input `lobeSynthesis`"),
                std::string::npos);
    write(dir / "shaders/custom_node.hlsl", unrealWrapper(ush, code));
    compile("-D -e main -S frag -V -o " + (dir / "unreal.spv").string(),
            dir / "shaders/custom_node.hlsl", dir / "unreal.spv");
  }
}

// Godot 4 compiles a spatial shader to GLSL 4.50 for Vulkan: its uniforms become
// bindings, varyings and built-ins variables of the stage, vertex(), fragment() and
// light() functions of its own main. This emulation does the same with regular
// expressions; it checks the GLSL that Godot's language shares, not Godot's own rules.
std::string godotAsGlsl(std::string s) {
  s = std::regex_replace(s, std::regex(R"(shader_type spatial;)"), "");
  int binding = 0;
  std::string out;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);) {
    std::smatch m;
    if (std::regex_match(line, m, std::regex(R"(uniform (sampler2DArray|sampler2D) (\w+)\s*:.*;)")))
      line = "layout(set = 0, binding = " + std::to_string(binding++) + ") uniform " + m[1].str() +
             " " + m[2].str() + ";";
    else if (std::regex_match(line, m, std::regex(R"(uniform (\w+ \w+ = .*;.*))")))
      line = m[1].str();
    else if (std::regex_match(line, m, std::regex(R"(varying (.*))")))
      line = m[1].str();
    out += line + "\n";
  }
  return "#version 450\n"
         "vec2 UV; vec3 TANGENT; vec3 BINORMAL; vec3 NORMAL; vec3 LIGHT; vec3 VIEW;\n"
         "float ATTENUATION; vec3 LIGHT_COLOR; vec3 DIFFUSE_LIGHT; vec3 ALBEDO;\n" +
         out +
         "layout(location = 0) in vec2 uvIn;\nlayout(location = 1) in vec3 frame[5];\n"
         "layout(location = 0) out vec4 colour;\n"
         "void main() {\n  UV = uvIn; TANGENT = frame[0]; BINORMAL = frame[1]; NORMAL = "
         "frame[2];\n  LIGHT = frame[3]; VIEW = frame[4]; ATTENUATION = 1.0; LIGHT_COLOR = "
         "vec3(1.0); DIFFUSE_LIGHT = vec3(0.0);\n  vertex();\n  fragment();\n  light();\n"
         "  colour = vec4(DIFFUSE_LIGHT * ALBEDO, 1.0);\n}\n";
}

TEST_F(ExportCompile, GodotShaderCompilesInsideAnEmulationOfGodotsWrapper) {
  for (const auto& [profile, _] : kProfiles) {
    SCOPED_TRACE(profile);
    const fs::path dir = dirOf("godot", profile);
    const std::string gd = slurp(dir / "shaders/lobe_srbf.gdshader");
    ASSERT_EQ(gd.find("texture("), std::string::npos) << "implicit-derivative fetch in light()";
    write(dir / "godot.frag", godotAsGlsl(gd));
    compile("-V -S frag -o " + (dir / "godot.spv").string(), dir / "godot.frag", dir / "godot.spv");
  }
}

// No fetch inside the model's branches: the accessors read lobeT[], filled once at
// the entry point by LOBE_FETCH_TEXEL (Godot: explicit levels, checked above).
TEST_F(ExportCompile, ParameterFetchesHappenOnlyAtTheEntryPoint) {
  for (const auto& [profile, _] : kProfiles) {
    SCOPED_TRACE(profile);
    for (const char* file : {"shaders/lobe_srbf.glsl", "shaders/lobe_srbf.hlsl"}) {
      const std::string s = slurp(dirOf("exr", profile) / file);
      const std::size_t accessors = s.find("vec3 srbfMu(int j) {");
      ASSERT_NE(accessors, std::string::npos) << file;
      EXPECT_EQ(s.find("LOBE_FETCH(", accessors), std::string::npos) << file;
      const std::size_t entry = s.find("vec3 lobeReconstruct(vec2 uv");
      ASSERT_NE(entry, std::string::npos) << file;
      EXPECT_GT(s.find("LOBE_FETCH_TEXEL(uv);", accessors), entry) << file;
    }
  }
}

// Section 6.3's coordinate map S: written with its mips, documented in the manifest,
// and read by the GLSL, HLSL, Godot, Unity and Unreal shaders (compiled above with
// every profile); the Unity and Unreal products also get S's finest level alone.
TEST_F(ExportCompile, SynthesisProfileWritesTheMapAndShadersReadThroughIt) {
  for (const std::string& preset : kPresets) {
    SCOPED_TRACE(preset);
    const fs::path dir = dirOf(preset, "synthesis");
    const auto manifest = nlohmann::json::parse(slurp(dir / "manifest.json"));
    const auto& t = manifest["texture_synthesis"];
    EXPECT_EQ(t["requested"], true);
    EXPECT_EQ(t["implemented"], true);
    EXPECT_EQ(t["width"], 16);  // 4 x the 4 x 4 sample
    EXPECT_EQ(t["mips"], 5);
    EXPECT_TRUE(fs::exists(dir / t["file"].get<std::string>()));
    EXPECT_TRUE(readsThroughSynthesis(slurp(dir / "shaders/lobe_srbf.glsl")));
    EXPECT_TRUE(readsThroughSynthesis(slurp(dir / "shaders/lobe_srbf.hlsl")));
    const auto plain = nlohmann::json::parse(slurp(dirOf(preset, "full") / "manifest.json"));
    EXPECT_EQ(plain["texture_synthesis"]["requested"], false);
    EXPECT_FALSE(fs::exists(dirOf(preset, "full") / "textures/synthesis.exr"));
  }
  EXPECT_TRUE(
      readsThroughSynthesis(slurp(dirOf("godot", "synthesis") / "shaders/lobe_srbf.gdshader")));
  for (const auto& [preset, file] :
       {std::pair{"unity", "shaders/LobeSrbf.hlsl"}, {"unreal", "shaders/LobeSrbf.ush"}}) {
    SCOPED_TRACE(preset);
    const fs::path dir = dirOf(preset, "synthesis");
    EXPECT_TRUE(readsThroughSynthesis(slurp(dir / file)));
    EXPECT_TRUE(fs::exists(dir / preset / "synthesis.exr"));
    EXPECT_FALSE(fs::exists(dirOf(preset, "full") / preset / "synthesis.exr"));
  }
}

// The import scripts, as far as this machine can check them: the C# against a stub
// of the Unity names it uses (mcs), the Python compiled (py_compile), the GDScript's
// brackets and tab indentation (Godot's own parser is not available here).
TEST_F(ExportCompile, EngineImportScriptsAreCheckedAsFarAsPossibleHere) {
  const fs::path unity = dirOf("unity", "full");
  const fs::path stub = fs::path(LOBE_SOURCE_DIR) / "tests/io/engine_stubs/UnityApiStub.cs";
  const ToolResult cs = runTool(
      LOBE_MCS, "-target:library -warnaserror -out:" + (unity / "LobeImport.dll").string() + " " +
                    (unity / "unity/Editor/LobeImport.cs").string() + " " + stub.string());
  EXPECT_EQ(cs.code, 0) << cs.output;
  const fs::path py = dirOf("unreal", "full") / "unreal/lobe_import.py";
  const ToolResult pc = runTool(LOBE_PYTHON3, "-m py_compile " + py.string());
  EXPECT_EQ(pc.code, 0) << pc.output;
  const std::string gd = slurp(dirOf("godot", "full") / "godot/lobe_import.gd");
  EXPECT_NE(gd.find("extends EditorScript"), std::string::npos);
  EXPECT_NE(gd.find("func _run() -> void:"), std::string::npos);
  for (const auto& [open, close] : {std::pair{'(', ')'}, {'[', ']'}, {'{', '}'}})
    EXPECT_EQ(std::count(gd.begin(), gd.end(), open), std::count(gd.begin(), gd.end(), close))
        << open;
  EXPECT_FALSE(std::regex_search(gd, std::regex(R"(\n +\S)"))) << "space indentation";
  for (const auto& [preset, script] : {std::pair{"unity", "LobeImport.cs"},
                                       {"unreal", "lobe_import.py"},
                                       {"godot", "lobe_import.gd"}})
    EXPECT_NE(slurp(dirOf(preset, "full") / "README.md").find(script), std::string::npos) << script;
}

}  // namespace
