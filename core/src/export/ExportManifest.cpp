// manifest.json of an export (docs/EXPORT.md, "Manifest keys").

#include "ExportManifest.h"

#include <algorithm>

#include "lobe/model/ModelConstants.h"

namespace lobe::exports {

using nlohmann::json;

json manifestOf(const ExportModel& m, const json& arrays, const ExportOptions& options,
                int projectLobes, int lights) {
  json params = json::array();
  for (int i = 0; i < m.layout.size(); ++i) {
    const ParameterSource& s = m.source[std::size_t(i)];
    json p = {{"name", m.parameterName(i)}};
    if (s.slot < 0) {
      p["constant"] = s.value;
    } else {
      const Slot& slot = m.slots[std::size_t(s.slot)];
      p["texture"] = toString(slot.category);
      p["layer"] = slot.layer;
      p["channel"] = std::string(1, "RGBA"[slot.channel]);
      p["stored_as"] = slot.name;
    }
    params.push_back(p);
  }
  json mips = json::array();
  for (std::size_t i = 0; i < m.levels.size(); ++i)
    mips.push_back({{"mip", i},
                    {"project_mip", int(i) + m.firstMip},
                    {"pyramid_level", m.levels[i].pyramidLevel},
                    {"width", m.levels[i].width},
                    {"height", m.levels[i].height}});
  double lambdaLo = 0, lambdaHi = 0, muLo = 0, muHi = 0, alphaLo = 0, alphaHi = 0;
  bool first = true;
  for (const ExportLevel& l : m.levels)
    for (int t = 0; t < l.width * l.height; ++t) {
      const double* x = l.params.data() + std::size_t(t) * std::size_t(m.layout.size());
      for (int i = 0; i < m.layout.size(); ++i) {
        const double v = x[i];
        double *lo = nullptr, *hi = nullptr;
        if (i < m.layout.xiOffset())
          lo = &muLo, hi = &muHi;
        else if (i >= m.layout.lambdaOffset() && i < m.layout.alphaOffset())
          lo = &lambdaLo, hi = &lambdaHi;
        else if (i >= m.layout.alphaOffset())
          lo = &alphaLo, hi = &alphaHi;
        if (!lo) continue;
        if (first) {
          muLo = muHi = x[0];
          lambdaLo = lambdaHi = x[m.layout.lambdaOffset()];
          alphaLo = alphaHi = x[m.layout.alphaOffset()];
          first = false;
        }
        *lo = std::min(*lo, v), *hi = std::max(*hi, v);
      }
    }
  json j;
  j["format"] = "lobe-srbf-export";
  j["version"] = 1;
  j["generator"] = std::string("lobe ") + LOBE_VERSION;
  j["preset"] = toString(options.preset);
  j["model"] =
      "rho^(l, v) = sum_j mu_j prod_n exp(lambda_jn (psi_n . xi_jn - 1)), psi_n = (alpha_1n l + "
      "alpha_2n v) / sqrt(|alpha_1n l + alpha_2n v|^2 + psi_epsilon^2) (Tsai et al. 2011, Eq. "
      "(8)/(11)/(12); docs/EXPORT.md)";
  j["lobes"] = m.layout.J;
  j["variates"] = m.layout.Np;
  j["project_lobes"] = projectLobes;
  j["lobe_origin"] = m.lobeOrigin;
  j["layout"] = "mu[J][3] | xi[J][Np][3] (unit) | lambda[J][Np] | alpha[Np][2]";
  j["parameters"] = params;
  j["textures"] = arrays;
  j["mips"] = mips;
  j["value_ranges"] = {{"mu", {muLo, muHi}},
                       {"centre", {-1.0, 1.0}},
                       {"lambda", {lambdaLo, lambdaHi}},
                       {"alpha", {alphaLo, alphaHi}}};
  j["direction_convention"] =
      "unit vectors in the surface's tangent frame, z up (the normal), x along +u, y along -v "
      "(up the image); l points towards the light, v towards the viewer";
  j["uv_convention"] = "texel (x, y) at uv ((x + 0.5) / W, (y + 0.5) / H); v = 0 is the top row";
  j["units"] =
      "rho is a reflectance ratio: reflected radiance per unit irradiance perpendicular to the "
      "light, linear RGB, as measured; lambda, alpha and centres are dimensionless";
  j["cosine_included"] = true;
  j["precision"] = toString(m.precision);
  j["guards"] = {{"psi_epsilon", model::kPsiEpsilon},
                 {"exponent_max", model::kExponentMax},
                 {"centre_norm_min", model::kCentreNormMin}};
  j["lights"] = lights;
  j["shaders"] = {{"glsl", "shaders/lobe_srbf.glsl"}, {"hlsl", "shaders/lobe_srbf.hlsl"}};
  if (options.scene) j["scene_profile"] = toJson(*options.scene);
  return j;
}

}  // namespace lobe::exports
