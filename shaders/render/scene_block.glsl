// The per-frame uniform block of the scene programs; C++ twin: SceneBlock in
// gpu/src/SceneBlock.h (its std140 offsets are static_asserted there).
layout(std140, binding = LOBE_BLOCK_SCENE) uniform Scene {
  mat4 viewProjection;
  vec4 eye;                               // xyz: world position
  vec4 uvTiling;                          // xy: repeats of the sample over the mesh's uv
  vec4 lightDirection[LOBE_MAX_LIGHTS];   // xyz: unit, towards the light (world)
  vec4 lightIrradiance[LOBE_MAX_LIGHTS];  // rgb: E_i
  ivec4 lightCount;                       // x
} scene;
