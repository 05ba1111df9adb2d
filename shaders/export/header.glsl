// GLSL header of a generated export shader (core/export/ShaderGenerator): the
// texture arrays of section 6.3 and the fetch the generated accessors use. The
// includer puts its own #version (4.30 core, or 3.00 es) first. Texel (x, y) of the
// export is at uv ((x + 0.5) / W, (y + 0.5) / H) with v = 0 the top row of the EXR
// files; mip m of each array is the export's mip m (docs/EXPORT.md).

#if LOBE_HAS_COEFFICIENTS
uniform sampler2DArray lobeCoefficients;
#endif
#if LOBE_HAS_CENTRES
uniform sampler2DArray lobeCentres;
#endif
#if LOBE_HAS_ALPHAS
uniform sampler2DArray lobeAlphas;
#endif

vec2 lobeUv;  // set by lobeReconstruct / lobeRadiance
#define LOBE_SET_UV(uv) lobeUv = (uv)
#ifndef LOBE_FETCH
// The hardware's trilinear filter on the parameters: filter-then-reconstruct.
#define LOBE_FETCH(tex, layer) texture(tex, vec3(lobeUv, float(layer)))
#endif
