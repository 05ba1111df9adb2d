// Section 6.3's coordinate map S (docs/EXPORT.md, "Texture synthesis"), after
// common.glsl when the export has one (LOBE_SYNTHESIS): uv spans the synthesized
// surface of LOBE_SURFACE_WIDTH x LOBE_SURFACE_HEIGHT finest-level texels, whose
// texel p of mip m shows the arrays' texel S_m(p) of mip m. LOBE_FETCH_TEXEL(uv)
// blends the arrays at the taps GL's bilinear filter would read on the surface at
// the two mips around its level of detail, each tap read through S, so the filter
// crosses the surface's synthesized neighbours; the level of detail comes from the
// surface uv's derivatives (never from S, whose jumps at seams would pick coarse
// mips there). As in the renderer (render/parameters.glsl), the two mips are
// blended over the middle half of each level interval only (level weight
// clamp(2 fract(lod) - 1/2, 0, 1)): 4 taps where it is 0 or 1, 8 in between.
//
// lobeSynthesisTaps(uv) finds the taps' surface texels; LOBE_FETCH_TEXEL reads S at
// them where the texture is in scope (the Unity and Unreal products get S as a node
// input, like the arrays). Those products import S without its mips (an engine
// would average coordinates): they define LOBE_SYNTHESIS_FROM_FINEST, and S_m(q) is
// computed from mip 0 as synth::coordinateMips defines it, the same numbers the
// stored mips hold. Unity counts texel rows from the bottom of an image
// (LOBE_ROWS_FROM_BOTTOM): the taps are found in the export's convention (v = 0 the
// top row) and only the fetches flip their rows.

LOBE_STATIC ivec2 lobeTapSurface[8];
LOBE_STATIC int lobeTapLevel[8];
LOBE_STATIC float lobeTapWeight[8];
LOBE_STATIC int lobeTapCount;

// t modulo size, for negative t too (GLSL leaves % of negative numbers undefined).
ivec2 lobeWrap(ivec2 t, ivec2 size) {
  return t - size * ivec2(floor(vec2(t) / vec2(size)));
}

// Mip `level` of a chain whose finest level is size0: max(1, size0 >> level).
ivec2 lobeMipSize(ivec2 size0, int level) {
  return max(size0 >> level, ivec2(1, 1));
}

// Texel t (export convention) of an image of `size` texels as the fetch addresses it.
ivec2 lobeRow(ivec2 t, ivec2 size) {
#ifdef LOBE_ROWS_FROM_BOTTOM
  return ivec2(t.x, size.y - 1 - t.y);
#else
  return t;
#endif
}

// Where the fetch of S_level(q) reads S, and the sample texel it names.
ivec2 lobeSynthesisTexel(ivec2 q, int level) {
  ivec2 surface = ivec2(LOBE_SURFACE_WIDTH, LOBE_SURFACE_HEIGHT);
#ifdef LOBE_SYNTHESIS_FROM_FINEST
  return lobeRow(min(q * (1 << level), surface - ivec2(1, 1)), surface);
#else
  return lobeRow(q, lobeMipSize(surface, level));
#endif
}
int lobeSynthesisLevel(int level) {
#ifdef LOBE_SYNTHESIS_FROM_FINEST
  return 0;
#else
  return level;
#endif
}
ivec2 lobeSampleTexel(vec2 s, int level) {
  ivec2 size = lobeMipSize(ivec2(LOBE_WIDTH, LOBE_HEIGHT), level);
  ivec2 t = ivec2(s + 0.5);
#ifdef LOBE_SYNTHESIS_FROM_FINEST
  t = min(t / (1 << level), size - ivec2(1, 1));
#endif
  return lobeRow(t, size);
}

// The taps at uv; call it where control flow is uniform (it takes derivatives).
void lobeSynthesisTaps(vec2 uv) {
#ifdef LOBE_ROWS_FROM_BOTTOM
  uv.y = 1.0 - uv.y;
#endif
  vec2 t = uv * vec2(float(LOBE_SURFACE_WIDTH), float(LOBE_SURFACE_HEIGHT));
  vec2 dx = dFdx(t);
  vec2 dy = dFdy(t);
  float lod = 0.5 * log2(max(max(dot(dx, dx), dot(dy, dy)), 1e-12));
  lod = clamp(lod, 0.0, float(LOBE_SYNTHESIS_MIPS - 1));
  lod = floor(lod) + clamp(2.0 * fract(lod) - 0.5, 0.0, 1.0);
  int level0 = int(floor(lod));
  float f = lod - float(level0);
  lobeTapCount = f == 0.0 ? 4 : 8;
  for (int i = 0; i < 2; ++i) {
    int level = min(level0 + i, LOBE_SYNTHESIS_MIPS - 1);
    ivec2 size = lobeMipSize(ivec2(LOBE_SURFACE_WIDTH, LOBE_SURFACE_HEIGHT), level);
    vec2 st = uv * vec2(size) - 0.5;
    vec2 base = floor(st);
    vec2 w = st - base;
    float levelWeight = i == 0 ? 1.0 - f : f;
    for (int k = 0; k < 4; ++k) {
      ivec2 o = ivec2(k & 1, k >> 1);
      lobeTapSurface[4 * i + k] = lobeSynthesisTexel(lobeWrap(ivec2(base) + o, size), level);
      lobeTapLevel[4 * i + k] = level;
      lobeTapWeight[4 * i + k] =
          levelWeight * (o.x == 1 ? w.x : 1.0 - w.x) * (o.y == 1 ? w.y : 1.0 - w.y);
    }
  }
}
