// Section 6.3's coordinate map S (docs/EXPORT.md, "Texture synthesis"), after
// common.glsl when the export has one (LOBE_SYNTHESIS): uv spans the synthesized
// surface of LOBE_SURFACE_WIDTH x LOBE_SURFACE_HEIGHT finest-level texels, whose
// texel p of mip m shows the arrays' texel S_m(p) of mip m. LOBE_FETCH_TEXEL(uv)
// blends the arrays at the 4 taps GL's bilinear filter would read on the surface at
// the mip nearest its level of detail (LINEAR_MIPMAP_NEAREST, as the renderer does),
// each tap read through S, so the filter crosses the surface's synthesized
// neighbours; the level of detail comes from the surface uv's derivatives (never
// from S, whose jumps at seams would pick coarse mips there).

LOBE_STATIC ivec2 lobeTapTexel[4];
LOBE_STATIC int lobeTapLevel;
LOBE_STATIC float lobeTapWeight[4];

// t modulo size, for negative t too (GLSL leaves % of negative numbers undefined).
ivec2 lobeWrap(ivec2 t, ivec2 size) {
  return t - size * ivec2(floor(vec2(t) / vec2(size)));
}

// The taps at uv; call it where control flow is uniform (it takes derivatives).
void lobeSynthesisTaps(vec2 uv) {
  vec2 t = uv * vec2(float(LOBE_SURFACE_WIDTH), float(LOBE_SURFACE_HEIGHT));
  vec2 dx = dFdx(t);
  vec2 dy = dFdy(t);
  float lod = 0.5 * log2(max(max(dot(dx, dx), dot(dy, dy)), 1e-12));
  lod = clamp(lod, 0.0, float(LOBE_SYNTHESIS_MIPS - 1));
  int level = int(floor(lod + 0.5));
  ivec2 size = max(ivec2(LOBE_SURFACE_WIDTH, LOBE_SURFACE_HEIGHT) >> level, ivec2(1, 1));
  vec2 st = uv * vec2(size) - 0.5;
  vec2 base = floor(st);
  vec2 w = st - base;
  lobeTapLevel = level;
  for (int k = 0; k < 4; ++k) {
    ivec2 o = ivec2(k & 1, k >> 1);
    ivec2 q = lobeWrap(ivec2(base) + o, size);
    lobeTapTexel[k] = ivec2(LOBE_SYNTHESIS_AT(q, level) + 0.5);
    lobeTapWeight[k] = (o.x == 1 ? w.x : 1.0 - w.x) * (o.y == 1 ? w.y : 1.0 - w.y);
  }
}
