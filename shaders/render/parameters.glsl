// The fitted parameters as 2D texture arrays, one per category, one mip level per
// pyramid level (section 6.3; gpu/ParameterTextures.h gives the layers), and the
// accessors that common/srbf.glsl declares. A loader first gathers one texel's
// parameters into registers, filtered by the hardware (filter-then-reconstruct) or
// fetched exactly (reconstruct-then-filter); srbfEvaluate then reads them once per
// light.
//
// Uniforms shared by every render program:
//   btfLod     < 0: the hardware's level of detail; >= 0: that (fractional) mip level
//   btfRepeat  wrap texel coordinates (a tiled surface) rather than clamp (a slice)

layout(binding = LOBE_UNIT_MU) uniform sampler2DArray srbfMuTexture;
layout(binding = LOBE_UNIT_CENTRE) uniform sampler2DArray srbfCentreTexture;
layout(binding = LOBE_UNIT_ALPHA) uniform sampler2DArray srbfAlphaTexture;

uniform float btfLod;
uniform bool btfRepeat;

#define LOBE_ALPHA_LAYERS ((LOBE_NP + 1) / 2)

vec3 texelMu[LOBE_J];
vec4 texelCentre[LOBE_J * LOBE_NP];  // xyz = xiHat (normalised here), w = lambda
vec4 texelAlpha[LOBE_ALPHA_LAYERS];  // (alpha_2m, alpha_2m+1)

vec3 srbfMu(int j) { return texelMu[j]; }
vec3 srbfCentreHat(int j, int n) { return texelCentre[j * LOBE_NP + n].xyz; }
float srbfLambda(int j, int n) { return texelCentre[j * LOBE_NP + n].w; }
vec2 srbfAlpha(int n) {
  vec4 a = texelAlpha[n / 2];
  return (n % 2 == 0) ? a.xy : a.zw;
}

#include "../common/srbf.glsl"

// A blend of unit centres is shorter than 1 (and a texel's is 1 only to half
// precision): normalise like model::evaluate does, with its guard.
void normaliseCentres() {
  for (int i = 0; i < LOBE_J * LOBE_NP; ++i) {
    vec3 xi = texelCentre[i].xyz;
    texelCentre[i].xyz = xi / max(length(xi), float(LOBE_CENTRE_NORM_MIN));
  }
}

vec4 sampleParameter(sampler2DArray s, vec3 uvLayer) {
  return btfLod < 0.0 ? texture(s, uvLayer) : textureLod(s, uvLayer, btfLod);
}

// One stored texel of one mip level, exactly.
void loadTexelParameters(ivec2 texel, int level) {
  for (int j = 0; j < LOBE_J; ++j) texelMu[j] = texelFetch(srbfMuTexture, ivec3(texel, j), level).rgb;
  for (int i = 0; i < LOBE_J * LOBE_NP; ++i)
    texelCentre[i] = texelFetch(srbfCentreTexture, ivec3(texel, i), level);
  for (int m = 0; m < LOBE_ALPHA_LAYERS; ++m)
    texelAlpha[m] = texelFetch(srbfAlphaTexture, ivec3(texel, m), level);
  normaliseCentres();
}

// The 8 texels and weights of GL's trilinear filter (GL_LINEAR_MIPMAP_LINEAR with
// the wrap mode of btfRepeat) at uv, for reconstruct-then-filter: the same level of
// detail the hardware picks (textureQueryLod), or btfLod.
struct TrilinearTaps {
  ivec2 texel[8];
  int level[8];
  float weight[8];
};

ivec2 wrapTexel(ivec2 t, ivec2 size) {
  return btfRepeat ? ((t % size) + size) % size : clamp(t, ivec2(0), size - 1);
}

// GL's taps at level of detail lod over a chain whose mip m is max(1, size0 >> m).
TrilinearTaps trilinearTapsAt(vec2 uv, float lod, int maxLevel, ivec2 size0) {
  int level0 = int(floor(lod));
  float f = lod - float(level0);
  TrilinearTaps taps;
  for (int i = 0; i < 2; ++i) {
    int level = min(level0 + i, maxLevel);
    ivec2 size = max(size0 >> level, ivec2(1));
    vec2 st = uv * vec2(size) - 0.5;
    ivec2 base = ivec2(floor(st));
    vec2 w = st - vec2(base);
    float levelWeight = i == 0 ? 1.0 - f : f;
    for (int k = 0; k < 4; ++k) {
      ivec2 o = ivec2(k & 1, k >> 1);
      taps.texel[4 * i + k] = wrapTexel(base + o, size);
      taps.level[4 * i + k] = level;
      taps.weight[4 * i + k] =
          levelWeight * (o.x == 1 ? w.x : 1.0 - w.x) * (o.y == 1 ? w.y : 1.0 - w.y);
    }
  }
  return taps;
}

#if LOBE_SYNTHESIS
// Section 6.3's coordinate map S (gpu/src/SynthesisTexture.h): uv spans the
// synthesized surface, whose texel p of mip m shows the sample texel S_m(p) of
// the parameters' mip m. The level of detail comes from the surface coordinates
// (GL's formula on uv's derivatives in surface texels), never from S, whose jumps
// at seams would pick coarse mips there; the 8 trilinear taps are surface texels,
// each read through S, so the filter blends the surface's synthesized neighbours.
layout(binding = LOBE_UNIT_SYNTHESIS) uniform usampler2D synthesisMap;

// The level of detail of the surface (GL's formula), clamped to [0, maxLevel].
float synthesisLod(vec2 uv, int maxLevel) {
  vec2 t = uv * vec2(textureSize(synthesisMap, 0));
  vec2 dx = dFdx(t), dy = dFdy(t);
  float lod = btfLod < 0.0 ? 0.5 * log2(max(max(dot(dx, dx), dot(dy, dy)), 1e-12)) : btfLod;
  return clamp(lod, 0.0, float(maxLevel));
}

TrilinearTaps trilinearTaps(vec2 uv) {
  int maxLevel = min(textureQueryLevels(synthesisMap), textureQueryLevels(srbfMuTexture)) - 1;
  ivec2 size0 = textureSize(synthesisMap, 0);
  TrilinearTaps taps = trilinearTapsAt(uv, synthesisLod(uv, maxLevel), maxLevel, size0);
  for (int k = 0; k < 8; ++k)
    taps.texel[k] = ivec2(texelFetch(synthesisMap, taps.texel[k], taps.level[k]).xy);
  return taps;
}

// Filter-then-reconstruct through S: the hardware cannot filter across S's seams, so
// the parameters are blended here, bilinearly across the surface's synthesized
// neighbours on the two mips around the surface's level of detail, then rho^ once
// per light. The two mips are blended over the middle half of each level interval
// only (the level weight clamp(2 fract(lod) - 1/2, 0, 1), a narrowed trilinear
// blend: 4 exact fetches per layer where it is 0 or 1, 8 in between): GL's full
// trilinear blend, 8 taps everywhere, costs 1.46 times the plain frame on
// llvmpipe, this one 1.16 times (docs/BENCHMARKS.md). Reconstruct-then-filter
// through S reads all 8 trilinear taps at GL's level of detail.
float synthesisBlendedLod(float lod) {
  return floor(lod) + clamp(2.0 * fract(lod) - 0.5, 0.0, 1.0);
}

void loadFilteredParameters(vec2 uv) {
  int maxLevel = min(textureQueryLevels(synthesisMap), textureQueryLevels(srbfMuTexture)) - 1;
  ivec2 size0 = textureSize(synthesisMap, 0);
  float lod = synthesisBlendedLod(synthesisLod(uv, maxLevel));
  TrilinearTaps taps = trilinearTapsAt(uv, lod, maxLevel, size0);
  int count = fract(lod) == 0.0 ? 4 : 8;  // a whole level: the 4 taps of levels[0]
  for (int j = 0; j < LOBE_J; ++j) texelMu[j] = vec3(0.0);
  for (int i = 0; i < LOBE_J * LOBE_NP; ++i) texelCentre[i] = vec4(0.0);
  for (int m = 0; m < LOBE_ALPHA_LAYERS; ++m) texelAlpha[m] = vec4(0.0);
  for (int k = 0; k < count; ++k) {
    float w = taps.weight[k];
    int level = taps.level[k];
    ivec2 p = ivec2(texelFetch(synthesisMap, taps.texel[k], level).xy);
    for (int j = 0; j < LOBE_J; ++j) texelMu[j] += w * texelFetch(srbfMuTexture, ivec3(p, j), level).rgb;
    for (int i = 0; i < LOBE_J * LOBE_NP; ++i)
      texelCentre[i] += w * texelFetch(srbfCentreTexture, ivec3(p, i), level);
    for (int m = 0; m < LOBE_ALPHA_LAYERS; ++m)
      texelAlpha[m] += w * texelFetch(srbfAlphaTexture, ivec3(p, m), level);
  }
  normaliseCentres();
}
#else
TrilinearTaps trilinearTaps(vec2 uv) {
  int maxLevel = textureQueryLevels(srbfMuTexture) - 1;
  // .x is the level the filter reads, already clamped to [0, maxLevel].
  float lod = btfLod < 0.0 ? textureQueryLod(srbfMuTexture, uv).x
                           : clamp(btfLod, 0.0, float(maxLevel));
  return trilinearTapsAt(uv, lod, maxLevel, textureSize(srbfMuTexture, 0).xy);
}

// Filter-then-reconstruct: the hardware's trilinear blend of the parameters at uv.
void loadFilteredParameters(vec2 uv) {
  for (int j = 0; j < LOBE_J; ++j) texelMu[j] = sampleParameter(srbfMuTexture, vec3(uv, j)).rgb;
  for (int i = 0; i < LOBE_J * LOBE_NP; ++i)
    texelCentre[i] = sampleParameter(srbfCentreTexture, vec3(uv, i));
  for (int m = 0; m < LOBE_ALPHA_LAYERS; ++m)
    texelAlpha[m] = sampleParameter(srbfAlphaTexture, vec3(uv, m));
  normaliseCentres();
}
#endif
