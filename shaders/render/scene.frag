// A mesh lit by directional lights, shaded with the BTF in each fragment's tangent
// frame (gpu/Mesh.h: x = T along +u, y = B up the image, z = N).
#include "scene_block.glsl"
#include "btf_shading.glsl"

in vec3 worldPosition;
in vec3 worldNormal;
in vec4 worldTangent;
in vec2 textureUv;

out vec4 colour;

// Interpolated normals turn away from the eye near silhouettes, where the view
// would leave the measured hemisphere: it is held this far (cos 87 degrees) above
// the horizon, past UBO2003's last ring (75 degrees) and UBO2014's (about 82).
const float kMinViewCosine = 0.05;

void main() {
  vec3 N = normalize(worldNormal);
  if (!gl_FrontFacing) N = -N;  // the back of the cloth: its mirror image
  vec3 T = normalize(worldTangent.xyz - N * dot(N, worldTangent.xyz));
  vec3 B = worldTangent.w * cross(N, T);
  mat3 toTangent = transpose(mat3(T, B, N));

  vec3 v = toTangent * normalize(scene.eye.xyz - worldPosition);
  v.z = max(v.z, kMinViewCosine * length(v.xy) / sqrt(1.0 - kMinViewCosine * kMinViewCosine));
  // Seen exactly from below (only the interpolated normal can do that): straight on.
  v = dot(v, v) > 0.0 ? normalize(v) : vec3(0.0, 0.0, 1.0);

  BtfLights lights;
  lights.count = min(scene.lightCount.x, LOBE_MAX_LIGHTS);
  for (int i = 0; i < LOBE_MAX_LIGHTS; ++i) {
    lights.l[i] = toTangent * scene.lightDirection[i].xyz;
    lights.E[i] = scene.lightIrradiance[i].rgb;
  }
  colour = vec4(btfRadiance(textureUv, v, lights), 1.0);
}
