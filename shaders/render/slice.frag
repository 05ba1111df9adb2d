// rho(l, v) over the texture for one (light, view) pair given in the tangent frame
// (gpu/Renderer.h renderSlice): the fitted texture image that `lobe slice` shows
// measured. Pixel (x, y) counted from the top row samples uv = ((x, y) + 0.5) / size:
// GL row 0 is the image's bottom row, so v runs against gl_FragCoord.y.
#include "btf_shading.glsl"

uniform vec3 sliceLight;
uniform vec3 sliceView;
uniform vec2 sliceSize;  // the viewport in pixels

out vec4 colour;

void main() {
  vec2 uv = vec2(gl_FragCoord.x, sliceSize.y - gl_FragCoord.y) / sliceSize;
  BtfLights lights;
  lights.l[0] = sliceLight;
  lights.E[0] = vec3(1.0);
  lights.count = 1;
  colour = vec4(btfRadiance(uv, sliceView, lights), 1.0);
}
