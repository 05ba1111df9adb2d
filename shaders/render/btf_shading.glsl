// Shading with a BTF, section 6.3: L_o = sum_i E_i rho(l_i, v), with l_i and v in
// the surface's tangent frame (z = the normal). Measured BTFs already hold the
// cosine, so there is no cos(theta_l) factor; a light below the horizon adds 0.
//
// LOBE_RENDER_MODE (the C++ RenderMode, injected with its values) picks rho:
//   LOBE_MODE_FILTER_THEN_RECONSTRUCT  hardware trilinear on the parameters, then
//                                      rho^ of Eq. (8)/(11) once per light
//   LOBE_MODE_RECONSTRUCT_THEN_FILTER  rho^ at the 8 trilinear texels, blended
//   LOBE_MODE_RAW_DATA                 the measured pairs, 9 per light

#include "parameters.glsl"
#if LOBE_RENDER_MODE == LOBE_MODE_RAW_DATA
#include "raw_btf.glsl"
#endif

struct BtfLights {
  vec3 l[LOBE_MAX_LIGHTS];  // tangent frame, unit
  vec3 E[LOBE_MAX_LIGHTS];  // irradiance, RGB
  int count;
};

vec3 btfRadiance(vec2 uv, vec3 v, BtfLights lights) {
  vec3 L = vec3(0.0);
#if LOBE_RENDER_MODE == LOBE_MODE_FILTER_THEN_RECONSTRUCT
  loadFilteredParameters(uv);
  for (int i = 0; i < lights.count; ++i)
    if (lights.l[i].z > 0.0) L += lights.E[i] * srbfEvaluate(lights.l[i], v);
#elif LOBE_RENDER_MODE == LOBE_MODE_RECONSTRUCT_THEN_FILTER
  TrilinearTaps taps = trilinearTaps(uv);
  for (int k = 0; k < 8; ++k) {
    // At a whole level (magnification, or an exact level of detail) half the taps
    // weigh 0: skip their 4 evaluations.
    if (taps.weight[k] == 0.0) continue;
    loadTexelParameters(taps.texel[k], taps.level[k]);
    for (int i = 0; i < lights.count; ++i)
      if (lights.l[i].z > 0.0) L += taps.weight[k] * lights.E[i] * srbfEvaluate(lights.l[i], v);
  }
#elif LOBE_RENDER_MODE == LOBE_MODE_RAW_DATA
  vec2 dx = dFdx(uv), dy = dFdy(uv);
  NearestThree views = rawNearestViews(v);
  for (int i = 0; i < lights.count; ++i)
    if (lights.l[i].z > 0.0) L += lights.E[i] * rawEvaluate(views, lights.l[i], uv, dx, dy);
#else
#error "LOBE_RENDER_MODE is not a RenderMode"
#endif
  return L;
}
