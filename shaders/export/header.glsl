// GLSL header of a generated export shader (core/export/ShaderGenerator): the
// texture arrays of section 6.3 and the fetch the generated code uses. The includer
// puts its own #version first: 430 core (OpenGL), 300 es (WebGL 2, GLES 3) or 450
// compiled for Vulkan (glslang -V: VULKAN is defined, the arrays get set and
// bindings). Texel (x, y) of the export is at uv ((x + 0.5) / W, (y + 0.5) / H) with
// v = 0 the top row of the EXR files; mip m of each array is the export's mip m
// (docs/EXPORT.md).

#ifdef GL_ES
// GLSL ES has no default precision for float in fragment shaders nor for samplers.
// highp: the values are signed half floats up to about +-32 (lambda), mediump's
// range but not its 10-bit precision once they are summed in an exponent.
precision highp float;
precision highp int;
precision highp sampler2DArray;
precision highp sampler2D;
#endif

#ifdef VULKAN
#ifndef LOBE_SET
#define LOBE_SET 0
#endif
#ifndef LOBE_BINDING_BASE
#define LOBE_BINDING_BASE 0
#endif
#define LOBE_UNIFORM(b) layout(set = LOBE_SET, binding = LOBE_BINDING_BASE + b) uniform
#else
#define LOBE_UNIFORM(b) uniform
#endif

#if LOBE_HAS_COEFFICIENTS
LOBE_UNIFORM(0) sampler2DArray lobeCoefficients;
#endif
#if LOBE_HAS_CENTRES
LOBE_UNIFORM(1) sampler2DArray lobeCentres;
#endif
#if LOBE_HAS_ALPHAS
LOBE_UNIFORM(2) sampler2DArray lobeAlphas;
#endif
#if LOBE_SYNTHESIS
// Section 6.3's coordinate map S (textures/synthesis.exr): read unfiltered.
LOBE_UNIFORM(3) sampler2D lobeSynthesis;
#endif
#define LOBE_STATIC
#define LOBE_FETCH_AT(tex, texel, layer, level) texelFetch(tex, ivec3(texel, layer), level)
#define LOBE_SYNTHESIS_AT(texel, level) texelFetch(lobeSynthesis, texel, level).xy

// One texel's stored layers, fetched once by LOBE_FETCH_TEXEL at the entry point
// (uniform control flow: the implicit derivatives pick the mip) and read by the
// accessors, so no texture fetch happens inside the model's branches.
vec4 lobeT[LOBE_TEXEL_LAYERS];
#ifndef LOBE_FETCH
// The hardware's trilinear filter on the parameters: filter-then-reconstruct.
#define LOBE_FETCH(tex, uv, layer) texture(tex, vec3(uv, float(layer)))
#endif
