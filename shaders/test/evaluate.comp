// Test entry point (tests/gpu/GlContextTest.cpp): rho^ of common/srbf.glsl at a
// list of (l, v) pairs for one texel, for comparison with model/SrbfReference.
layout(local_size_x = 64) in;

// One texel's parameters, unpacked on the CPU: mu (vec4 per lobe), xiHat and
// lambda (vec4 per lobe and variate: xyz = xiHat, w = lambda), alpha (vec4 per
// variate: xy).
layout(std430, binding = 0) readonly buffer Params {
  vec4 mu[LOBE_J];
  vec4 centre[LOBE_J * LOBE_NP];
  vec4 alpha[LOBE_NP];
} params;
layout(std430, binding = 1) readonly buffer Directions { vec4 lv[]; };  // l, v per pair
layout(std430, binding = 2) writeonly buffer Result { vec4 rhoHat[]; };

uniform int pairCount;

vec3 srbfMu(int j) { return params.mu[j].xyz; }
vec3 srbfCentreHat(int j, int n) { return params.centre[j * LOBE_NP + n].xyz; }
float srbfLambda(int j, int n) { return params.centre[j * LOBE_NP + n].w; }
vec2 srbfAlpha(int n) { return params.alpha[n].xy; }

#include "../common/srbf.glsl"

void main() {
  int k = int(gl_GlobalInvocationID.x);
  if (k >= pairCount) return;
  rhoHat[k] = vec4(srbfEvaluate(lv[2 * k].xyz, lv[2 * k + 1].xyz), 0.0);
}
