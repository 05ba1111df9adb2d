// The entry points of a generated export shader, after common/srbf.glsl.

// rho^(l, v) of Eq. (8)/(11) at uv, parameters filtered by the hardware
// (section 6.3: filter, then reconstruct). l, v: unit, tangent frame, z up.
vec3 lobeReconstruct(vec2 uv, vec3 l, vec3 v) {
  LOBE_SET_UV(uv);
  return srbfEvaluate(l, v);
}

// Section 6.3's shading: L_o = sum_i E_i rho^(l_i, v) over `count` lights. The BTF
// holds the cosine, so there is no cos(theta_l) factor; a light below the horizon
// adds 0.
vec3 lobeRadiance(vec2 uv, vec3 v, vec3 l[LOBE_MAX_LIGHTS], vec3 E[LOBE_MAX_LIGHTS], int count) {
  LOBE_SET_UV(uv);
  vec3 radiance = vec3(0.0, 0.0, 0.0);
  for (int i = 0; i < LOBE_MAX_LIGHTS; ++i)
    if (i < count && l[i].z > 0.0) radiance += E[i] * srbfEvaluate(l[i], v);
  return radiance;
}
