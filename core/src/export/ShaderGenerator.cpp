#include "lobe/export/ShaderGenerator.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "lobe/model/ModelConstants.h"
#include "lobe/util/Error.h"

namespace lobe::exports {

namespace {

// A float literal every target language reads the same way (9 digits: a float
// round-trips).
std::string literal(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  std::string s = buf;
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

const char* kTextureName[kCategoryCount] = {"lobeCoefficients", "lobeCentres", "lobeAlphas"};
const char* kSwizzle = "xyzw";

// Where each stored layer lives in the texel cache lobeT[] (category-major), and
// how an accessor reads a parameter: a constant, lobeT[k].c (prefetched), or for
// Godot a fetch with an explicit level in the accessor itself.
struct TexelLayout {
  int first[kCategoryCount] = {0, 0, 0};  // lobeT index of each category's layer 0
  int total = 0;
  explicit TexelLayout(const ExportModel& m) {
    for (int c = 0; c < kCategoryCount; ++c) {
      first[c] = total;
      total += m.layers(Category(c));
    }
  }
};

// The body of one accessor branch: the fetches it needs (Godot only) and the
// expression of each parameter.
struct Branch {
  std::string fetches;
  std::vector<std::string> values;
};

Branch branch(const ExportModel& m, const TexelLayout& t, bool prefetched,
              const std::vector<int>& params) {
  Branch b;
  std::set<std::pair<int, int>> fetched;  // (category, layer)
  for (int i : params) {
    const ParameterSource& src = m.source[std::size_t(i)];
    if (src.slot < 0) {
      b.values.push_back(literal(src.value));
      continue;
    }
    const Slot& s = m.slots[std::size_t(src.slot)];
    const int c = int(s.category);
    // Formatted, not "a" + ...: GCC 12's -Wrestrict false positive on short literals.
    char name[32];
    if (prefetched)
      std::snprintf(name, sizeof name, "lobeT[%d]", t.first[c] + s.layer);
    else
      std::snprintf(name, sizeof name, "t%d_%d", c, s.layer);
    const std::string var = name;
    if (!prefetched) {
      if (fetched.insert({c, s.layer}).second) {
        b.fetches += "    vec4 ";
        b.fetches += var;
        b.fetches += " = LOBE_FETCH(";
        b.fetches += kTextureName[c];
        b.fetches += ", lobe_fetch_uv, " + std::to_string(s.layer) + ");\n";
      }
    }
    b.values.push_back(var + "." + kSwizzle[s.channel]);
  }
  return b;
}

// LOBE_FETCH_TEXEL(uv): every stored layer into lobeT[], expanded at the entry point
// (where the Unity and Unreal products' texture parameters are in scope). Through
// section 6.3's coordinate map S: the taps of export/synthesis.glsl, S read at each
// tap, each layer fetched unfiltered at the sample texel S names and blended with
// the tap's weight.
std::string fetchTexelMacro(const ExportModel& m, const TexelLayout& t, bool synthesis) {
  if (synthesis) {
    std::string s =
        "#define LOBE_FETCH_TEXEL(uv) \\\n  lobeSynthesisTaps(uv); \\\n"
        "  for (int lobeI = 0; lobeI < LOBE_TEXEL_LAYERS; ++lobeI) lobeT[lobeI] = vec4(0.0, 0.0, "
        "0.0, 0.0); \\\n  for (int lobeK = 0; lobeK < lobeTapCount; ++lobeK) { \\\n"
        "    ivec2 lobeTexel = lobeSampleTexel(LOBE_SYNTHESIS_AT(lobeTapSurface[lobeK], "
        "lobeSynthesisLevel(lobeTapLevel[lobeK])), lobeTapLevel[lobeK]); \\";
    for (int c = 0; c < kCategoryCount; ++c)
      for (int layer = 0; layer < m.layers(Category(c)); ++layer)
        s += "\n    lobeT[" + std::to_string(t.first[c] + layer) + "] += lobeTapWeight[lobeK] * " +
             "LOBE_FETCH_AT(" + kTextureName[c] + ", lobeTexel, " + std::to_string(layer) +
             ", lobeTapLevel[lobeK]); \\";
    return s + "\n  }\n";
  }
  std::string s = "#define LOBE_FETCH_TEXEL(uv)";
  const char* sep = " \\\n  ";
  for (int c = 0; c < kCategoryCount; ++c)
    for (int layer = 0; layer < m.layers(Category(c)); ++layer) {
      s += sep;
      s += "lobeT[" + std::to_string(t.first[c] + layer) + "] = LOBE_FETCH(" + kTextureName[c] +
           ", uv, " + std::to_string(layer) + ")";
      sep = "; \\\n  ";
    }
  return s + "\n";
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + v[i];
  return s;
}

// The four accessors common/srbf.glsl declares, specialised to the export. Loops
// over j and n have constant bounds, so compilers unroll them and these chains fold.
std::string accessors(const ExportModel& m, bool prefetched) {
  const ParameterLayout& L = m.layout;
  const TexelLayout t(m);
  std::ostringstream o;
  o << "// mu_j, RGB (Eq. 8)\nvec3 srbfMu(int j) {\n";
  for (int j = 0; j < L.J; ++j) {
    const Branch b = branch(m, t, prefetched, {L.mu(j, 0), L.mu(j, 1), L.mu(j, 2)});
    o << "  if (j == " << j << ") {\n"
      << b.fetches << "    return vec3(" << join(b.values) << ");\n  }\n";
  }
  o << "  return vec3(0.0, 0.0, 0.0);\n}\n\n";
  o << "// xi_jn / |xi_jn|\nvec3 srbfCentreHat(int j, int n) {\n";
  for (int j = 0; j < L.J; ++j)
    for (int n = 0; n < L.Np; ++n) {
      const int i = L.xi(j, n);
      const Branch b = branch(m, t, prefetched, {i, i + 1, i + 2});
      // Normalised even when constant (the compiler folds it): a stored unit vector
      // is unit only to its precision, and the renderer normalises every centre.
      o << "  if (j == " << j << " && n == " << n << ") {\n"
        << b.fetches << "    return lobeCentreNormalise(vec3(" << join(b.values) << "));\n  }\n";
    }
  o << "  return vec3(0.0, 0.0, 1.0);\n}\n\n";
  o << "// lambda_jn\nfloat srbfLambda(int j, int n) {\n";
  for (int j = 0; j < L.J; ++j)
    for (int n = 0; n < L.Np; ++n) {
      const Branch b = branch(m, t, prefetched, {L.lambda(j, n)});
      o << "  if (j == " << j << " && n == " << n << ") {\n"
        << b.fetches << "    return " << b.values[0] << ";\n  }\n";
    }
  o << "  return 0.0;\n}\n\n";
  o << "// (alpha_1n, alpha_2n) of Eq. (12)\nvec2 srbfAlpha(int n) {\n";
  for (int n = 0; n < L.Np; ++n) {
    const Branch b = branch(m, t, prefetched, {L.alpha(n, 0), L.alpha(n, 1)});
    o << "  if (n == " << n << ") {\n"
      << b.fetches << "    return vec2(" << join(b.values) << ");\n  }\n";
  }
  o << "  return vec2(1.0, 1.0);\n}\n";
  return o.str();
}

std::string define(const std::string& name, const std::string& value) {
  return "#define " + name + " " + value + "\n";
}

}  // namespace

std::string generateShader(const ExportModel& m, const ShaderOptions& options,
                           const ShaderSourceReader& read) {
  if (!read) throw WorkError("export: no shader source reader was given");
  const ShaderLanguage lang = options.language;
  const bool godot = lang == ShaderLanguage::Godot;
  const bool glsl = lang == ShaderLanguage::Glsl;
  const TexelLayout t(m);
  // Every language reads through S where the export has one (docs/EXPORT.md,
  // "Texture synthesis"); Unity's and Unreal's products take S as a node input.
  const bool synthesis = options.synthesisMips > 0;
  std::ostringstream o;
  o << "// Generated by `lobe export` from shaders/common/srbf.glsl and shaders/export/. Do not "
       "edit.\n"
    << "// rho^(l, v) of Eq. (8)/(11): J = " << m.layout.J << " lobes, Np = " << m.layout.Np
    << " variates, " << m.slots.size() << " stored numbers per texel, "
    << (m.layout.size() - int(std::count_if(m.source.begin(), m.source.end(),
                                            [](const ParameterSource& s) { return s.slot >= 0; })))
    << " compiled-in constants.\n"
    << "// Directions: unit vectors in the tangent frame, z up (docs/EXPORT.md).\n";
  o << define("LOBE_J", std::to_string(m.layout.J))
    << define("LOBE_NP", std::to_string(m.layout.Np))
    << define("LOBE_MAX_LIGHTS", std::to_string(options.maxLights));
  for (const auto& [name, value] : model::shaderDefines()) o << define(name, value);
  o << define("LOBE_HAS_COEFFICIENTS", m.layers(Category::Coefficients) > 0 ? "1" : "0")
    << define("LOBE_HAS_CENTRES", m.layers(Category::Centres) > 0 ? "1" : "0")
    << define("LOBE_HAS_ALPHAS", m.layers(Category::Alphas) > 0 ? "1" : "0")
    << define("LOBE_TEXEL_LAYERS", std::to_string(std::max(1, t.total)))
    << define("LOBE_WIDTH", std::to_string(m.levels.empty() ? 1 : m.levels.front().width))
    << define("LOBE_HEIGHT", std::to_string(m.levels.empty() ? 1 : m.levels.front().height))
    << define("LOBE_SYNTHESIS", synthesis ? "1" : "0");
  if (synthesis)
    o << define("LOBE_SURFACE_WIDTH", std::to_string(options.surfaceWidth))
      << define("LOBE_SURFACE_HEIGHT", std::to_string(options.surfaceHeight))
      << define("LOBE_SYNTHESIS_MIPS", std::to_string(options.synthesisMips));
  o << define("SRBF_ACCESSORS_DEFINED", "1") << "\n";
  if (lang == ShaderLanguage::Unity) o << read("export/unity_fetch.hlsl") << "\n";
  if (lang == ShaderLanguage::Unreal) o << read("export/unreal_fetch.hlsl") << "\n";
  o << read(glsl    ? "export/header.glsl"
            : godot ? "export/header.gdshader"
                    : "export/header.hlsl")
    << "\n";
  if (!godot) o << fetchTexelMacro(m, t, synthesis) << "\n";
  o << read("export/common.glsl") << "\n";
  if (synthesis && !godot) o << read("export/synthesis.glsl") << "\n";
  o << accessors(m, !godot) << "\n";
  o << read("common/srbf.glsl") << "\n";
  // Godot gets its own entry points (vertex/fragment/light) instead of the library
  // functions, whose array parameters its shading language may not take.
  if (godot) {
    o << read("export/footer.gdshader");
  } else {
    o << read("export/reconstruct.glsl");
    if (lang == ShaderLanguage::Unity) o << read("export/unity_custom_function.hlsl");
  }
  return o.str();
}

}  // namespace lobe::exports
