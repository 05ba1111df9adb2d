
// Godot entry points: the BTF replaces Godot's BRDF. LIGHT_COLOR * ATTENUATION is
// the light's irradiance E (Godot folds pi into LIGHT_COLOR for physical lights;
// see README.md of the export).
void vertex() {
  lobe_uv = UV * lobe_tiling;
}

void fragment() {
  ALBEDO = vec3(1.0, 1.0, 1.0);
  lobe_tangent = TANGENT;
  lobe_binormal = BINORMAL;
  // GL's level of detail: log2 of the longer screen-space step in finest-level texels.
#if LOBE_SYNTHESIS
  vec2 surface = vec2(float(LOBE_SURFACE_WIDTH), float(LOBE_SURFACE_HEIGHT));
#else
  vec2 surface = vec2(float(LOBE_WIDTH), float(LOBE_HEIGHT));
#endif
  vec2 texels = lobe_uv * surface;
  vec2 dx = dFdx(texels);
  vec2 dy = dFdy(texels);
  lobe_lod = max(0.0, 0.5 * log2(max(max(dot(dx, dx), dot(dy, dy)), 1e-12)));
#if LOBE_SYNTHESIS
  // From the surface coordinates, never from S: S's seams would pick coarse mips.
  lobe_lod = min(lobe_lod, float(LOBE_SYNTHESIS_MIPS - 1));
  int level = int(floor(lobe_lod + 0.5));
  ivec2 size = max(ivec2(LOBE_SURFACE_WIDTH, LOBE_SURFACE_HEIGHT) >> level, ivec2(1, 1));
  vec2 st = fract(lobe_uv) * vec2(size);
  ivec2 q = min(ivec2(floor(st)), size - ivec2(1, 1));
  vec2 s = texelFetch(lobeSynthesis, q, level).xy + (st - floor(st));
  ivec2 sampleSize = max(ivec2(LOBE_WIDTH, LOBE_HEIGHT) >> level, ivec2(1, 1));
  lobe_sample_uv = s / vec2(sampleSize);
#endif
}

void light() {
  mat3 toTangent = transpose(mat3(normalize(lobe_tangent), normalize(lobe_binormal), NORMAL));
  vec3 l = toTangent * LIGHT;
  vec3 v = toTangent * VIEW;
  if (l.z > 0.0) DIFFUSE_LIGHT += ATTENUATION * LIGHT_COLOR * srbfEvaluate(l, v);
}
