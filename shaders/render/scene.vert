// A mesh in world space (gpu/Mesh.h): passes the tangent frame and the tiled uv.
#include "scene_block.glsl"

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec4 tangent;
layout(location = 3) in vec2 uv;

out vec3 worldPosition;
out vec3 worldNormal;
out vec4 worldTangent;
out vec2 textureUv;

void main() {
  worldPosition = position;
  worldNormal = normal;
  worldTangent = tangent;
  textureUv = uv * scene.uvTiling.xy;
  gl_Position = scene.viewProjection * vec4(position, 1.0);
}
