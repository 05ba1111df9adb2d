// The measured BTF for raw-data rendering (gpu/RawBtfTextures.h): pair k = v nL + l
// is layer k % LOBE_RAW_PAGE_LAYERS of page k / LOBE_RAW_PAGE_LAYERS, and a
// direction is blended from its 3 nearest measured ones with the continuous
// inverse-distance weights of gpu/NearestDirections.h (its CPU twin): 3 lights x 3
// views = 9 filtered fetches. Uses btfLod from parameters.glsl.

layout(binding = LOBE_UNIT_RAW) uniform sampler2DArray rawPages[LOBE_RAW_PAGES];
layout(binding = LOBE_UNIT_LIGHT_CANDIDATES) uniform usampler2DArray rawLightCandidates;
layout(binding = LOBE_UNIT_VIEW_CANDIDATES) uniform usampler2DArray rawViewCandidates;

layout(std140, binding = LOBE_BLOCK_RAW_DIRECTIONS) uniform RawDirections {
  vec4 rawLight[LOBE_RAW_LIGHTS];
  vec4 rawView[LOBE_RAW_VIEWS];
};

struct NearestThree {
  ivec3 index;
  vec3 weight;
};

// The cell of the polar map p = theta / 90deg (cos phi, sin phi) that holds w.
ivec2 rawCell(vec3 w, int grid) {
  float s = length(w.xy);
  float r = atan(s, w.z) / 1.57079632679;
  vec2 p = s > 0.0 ? w.xy / s * r : vec2(0.0);
  return clamp(ivec2(floor((p * 0.5 + 0.5) * float(grid))), ivec2(0), ivec2(grid - 1));
}

// Keeps the 4 smallest chord distances r (ascending) and their direction indices.
void rawInsert(inout vec4 r, inout ivec4 index, float d, int i) {
  if (d >= r.w) return;
  r.w = d;
  index.w = i;
  if (r.w < r.z) { r.zw = r.wz; index.zw = index.wz; }
  if (r.z < r.y) { r.yz = r.zy; index.yz = index.zy; }
  if (r.y < r.x) { r.xy = r.yx; index.xy = index.yx; }
}

// w_i ~ (r_4 - r_i) / (r_i + eps) over the 3 nearest (NearestDirections::blend).
NearestThree rawWeights(vec4 r, ivec4 index, int count) {
  NearestThree b;
  b.index = index.xyz;
  vec3 w = (vec3(r.w) - r.xyz) / (r.xyz + float(LOBE_RAW_EPSILON));
  // Fewer than 3 measured directions: the missing neighbours get no weight.
  if (count < 3) {
    w.z = 0.0;
    b.index.z = index.x;
  }
  if (count < 2) {
    w.y = 0.0;
    b.index.y = index.x;
  }
  float sum = w.x + w.y + w.z;
  // All four equidistant (a measure-zero set): share equally.
  b.weight = sum > 0.0 ? w / sum
                       : vec3(1.0, float(count > 1), float(count > 2)) / float(min(count, 3));
  return b;
}

NearestThree rawNearestLights(vec3 w) {
  ivec2 cell = rawCell(w, LOBE_RAW_LIGHT_GRID);
  vec4 r = vec4(4.0);  // beyond any chord
  ivec4 index = ivec4(0);
  for (int layer = 0; layer < LOBE_RAW_LIGHT_CANDIDATES / 4; ++layer) {
    uvec4 c = texelFetch(rawLightCandidates, ivec3(cell, layer), 0);
    for (int k = 0; k < 4; ++k)
      if (c[k] != uint(LOBE_RAW_NONE)) rawInsert(r, index, length(rawLight[c[k]].xyz - w), int(c[k]));
  }
  return rawWeights(r, index, LOBE_RAW_LIGHTS);
}

NearestThree rawNearestViews(vec3 w) {
  ivec2 cell = rawCell(w, LOBE_RAW_VIEW_GRID);
  vec4 r = vec4(4.0);
  ivec4 index = ivec4(0);
  for (int layer = 0; layer < LOBE_RAW_VIEW_CANDIDATES / 4; ++layer) {
    uvec4 c = texelFetch(rawViewCandidates, ivec3(cell, layer), 0);
    for (int k = 0; k < 4; ++k)
      if (c[k] != uint(LOBE_RAW_NONE)) rawInsert(r, index, length(rawView[c[k]].xyz - w), int(c[k]));
  }
  return rawWeights(r, index, LOBE_RAW_VIEWS);
}

// Pair k at uv, filtered like the parameters (the gradients come from the caller,
// computed where control flow is uniform: the page branch below is not).
vec3 rawPair(int k, vec2 uv, vec2 dx, vec2 dy) {
  int page = k / LOBE_RAW_PAGE_LAYERS;
  vec3 p = vec3(uv, float(k - page * LOBE_RAW_PAGE_LAYERS));
#if LOBE_RAW_PAGES == 1
  return btfLod < 0.0 ? textureGrad(rawPages[0], p, dx, dy).rgb : textureLod(rawPages[0], p, btfLod).rgb;
#else
  // Sampler arrays take only dynamically uniform indices (GLSL 4.30, 4.1.7).
  vec3 value = vec3(0.0);
  for (int i = 0; i < LOBE_RAW_PAGES; ++i)
    if (page == i)
      value = btfLod < 0.0 ? textureGrad(rawPages[i], p, dx, dy).rgb : textureLod(rawPages[i], p, btfLod).rgb;
  return value;
#endif
}

// rho(l, v) interpolated from the measured pairs, for one view blend and one light.
vec3 rawEvaluate(NearestThree views, vec3 l, vec2 uv, vec2 dx, vec2 dy) {
  NearestThree lights = rawNearestLights(l);
  vec3 rho = vec3(0.0);
  for (int b = 0; b < 3; ++b)
    for (int a = 0; a < 3; ++a) {
      float w = views.weight[b] * lights.weight[a];
      if (w > 0.0) rho += w * rawPair(views.index[b] * LOBE_RAW_LIGHTS + lights.index[a], uv, dx, dy);
    }
  return rho;
}
