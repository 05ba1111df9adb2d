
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
  vec2 texels = lobe_uv * vec2(float(LOBE_WIDTH), float(LOBE_HEIGHT));
  vec2 dx = dFdx(texels);
  vec2 dy = dFdy(texels);
  lobe_lod = max(0.0, 0.5 * log2(max(max(dot(dx, dx), dot(dy, dy)), 1e-12)));
}

void light() {
  mat3 toTangent = transpose(mat3(normalize(lobe_tangent), normalize(lobe_binormal), NORMAL));
  vec3 l = toTangent * LIGHT;
  vec3 v = toTangent * VIEW;
  if (l.z > 0.0) DIFFUSE_LIGHT += ATTENUATION * LIGHT_COLOR * srbfEvaluate(l, v);
}
