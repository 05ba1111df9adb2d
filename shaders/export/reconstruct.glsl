// The entry points of a generated export shader, after common/srbf.glsl.

// rho^(l, v) of Eq. (8)/(11) from the texel LOBE_FETCH_TEXEL(uv) fetched last.
// l, v: unit, tangent frame, z up.
vec3 lobeReconstructFetched(vec3 l, vec3 v) {
  return srbfEvaluate(l, v);
}

// Section 6.3's shading: L_o = sum_i E_i rho^(l_i, v) over `count` lights, from the
// texel fetched last. The BTF holds the cosine, so there is no cos(theta_l) factor;
// a light below the horizon adds 0. The branch is free to diverge: it reads no
// texture.
vec3 lobeRadianceFetched(vec3 v, vec3 l[LOBE_MAX_LIGHTS], vec3 E[LOBE_MAX_LIGHTS], int count) {
  vec3 radiance = vec3(0.0, 0.0, 0.0);
  for (int i = 0; i < LOBE_MAX_LIGHTS; ++i)
    if (i < count && l[i].z > 0.0) radiance += E[i] * srbfEvaluate(l[i], v);
  return radiance;
}

#ifndef LOBE_NO_TEXTURE_DECLARATIONS
// rho^(l, v) at uv, parameters filtered by the hardware (section 6.3: filter, then
// reconstruct). Call it in uniform control flow (it fetches with implicit derivatives).
vec3 lobeReconstruct(vec2 uv, vec3 l, vec3 v) {
  LOBE_FETCH_TEXEL(uv);
  return lobeReconstructFetched(l, v);
}

vec3 lobeRadiance(vec2 uv, vec3 v, vec3 l[LOBE_MAX_LIGHTS], vec3 E[LOBE_MAX_LIGHTS], int count) {
  LOBE_FETCH_TEXEL(uv);
  return lobeRadianceFetched(v, l, E, count);
}
#endif
