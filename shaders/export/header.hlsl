// HLSL header of a generated export shader (core/export/ShaderGenerator): maps the
// small GLSL vocabulary of shaders/common/srbf.glsl to HLSL, declares the texture
// arrays of section 6.3 and the fetch the generated code uses. The Unity and Unreal
// products define LOBE_NO_TEXTURE_DECLARATIONS and their own LOBE_FETCH (Unity also
// LOBE_FETCH_AT and LOBE_SYNTHESIS_AT) before this text
// (shaders/export/unity_fetch.hlsl, unreal_fetch.hlsl): their textures, S included,
// are function parameters, not globals (README.md of the export).

#define vec2 float2
#define vec3 float3
#define vec4 float4
#define ivec2 int2
#define ivec3 int3
#define inversesqrt rsqrt
#define mix lerp
#define fract frac
#define dFdx ddx
#define dFdy ddy
#define LOBE_STATIC static
#ifndef LOBE_FETCH_AT
#define LOBE_FETCH_AT(tex, texel, layer, level) tex.Load(int4(texel, layer, level))
#endif
#ifndef LOBE_SYNTHESIS_AT
#define LOBE_SYNTHESIS_AT(texel, level) lobeSynthesis.Load(int3(texel, level)).xy
#endif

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
#if LOBE_SYNTHESIS
Texture2D<float2> lobeSynthesis;  // section 6.3's coordinate map S, read with Load
#endif
#endif

// One texel's stored layers, fetched once by LOBE_FETCH_TEXEL at the entry point
// (uniform control flow: the implicit derivatives pick the mip) and read by the
// accessors, so no texture fetch happens inside the model's branches.
static float4 lobeT[LOBE_TEXEL_LAYERS];
#ifndef LOBE_FETCH
// The hardware's trilinear filter on the parameters: filter-then-reconstruct.
#define LOBE_FETCH(tex, uv, layer) tex.Sample(lobeSampler, float3(uv, float(layer)))
#endif
