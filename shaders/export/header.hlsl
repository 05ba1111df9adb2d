// HLSL header of a generated export shader (core/export/ShaderGenerator): maps the
// small GLSL vocabulary of shaders/common/srbf.glsl to HLSL, declares the texture
// arrays of section 6.3 and the fetch the generated accessors use. Define LOBE_FETCH
// (and LOBE_NO_TEXTURE_DECLARATIONS) before this text to read the arrays your own
// way, e.g. through Unity's or Unreal's texture macros (README.md of the export).

#define vec2 float2
#define vec3 float3
#define vec4 float4
#define ivec2 int2
#define ivec3 int3
#define inversesqrt rsqrt
#define mix lerp
#define fract frac

#ifndef LOBE_NO_TEXTURE_DECLARATIONS
#if LOBE_HAS_COEFFICIENTS
Texture2DArray lobeCoefficients;
#endif
#if LOBE_HAS_CENTRES
Texture2DArray lobeCentres;
#endif
#if LOBE_HAS_ALPHAS
Texture2DArray lobeAlphas;
#endif
SamplerState lobeSampler;  // trilinear, wrap (tiling) or clamp (one sample)
#endif

static float2 lobeUv;  // set by lobeReconstruct / lobeRadiance
#define LOBE_SET_UV(uv) lobeUv = (uv)
#ifndef LOBE_FETCH
// The hardware's trilinear filter on the parameters: filter-then-reconstruct.
#define LOBE_FETCH(tex, layer) tex.Sample(lobeSampler, float3(lobeUv, float(layer)))
#endif
