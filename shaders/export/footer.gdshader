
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
}

void light() {
  mat3 toTangent = transpose(mat3(normalize(lobe_tangent), normalize(lobe_binormal), NORMAL));
  vec3 l = toTangent * LIGHT;
  vec3 v = toTangent * VIEW;
  if (l.z > 0.0) DIFFUSE_LIGHT += ATTENUATION * LIGHT_COLOR * srbfEvaluate(l, v);
}
