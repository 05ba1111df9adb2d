// The data of the fitting compute shaders (fit/gradient.comp, fit/mu_system.comp):
// the bound BTF (direction pairs with their weights, rho of every texel of one
// page) and the parameters of the batch, one record per workgroup, read through
// the accessors that common/srbf.glsl declares.
//
// Every layout number comes from gpu/src/GlGradientBackend.cpp as a #define, where
// the C++ structs that mirror these blocks are checked with static_assert:
//   LOBE_UNIT_*         the texture units of the buffer textures;
//   LOBE_BINDING_*      the SSBO binding points;
//   LOBE_PARAM_STRIDE   vec4s per item record, LOBE_PARAM_MU / _CENTRE / _ALPHA the
//                       offsets of its mu_j, (xiHat_jn, lambda_jn) and alpha_n vec4s;
//   LOBE_THREADS        the workgroup size.
//
// The per-sample data are buffer textures rather than storage buffers: every sample
// reads them, and llvmpipe fetches texels as one vector gather where it loads from a
// storage buffer lane by lane (the value-only pass measured 40 % faster); on a GPU
// they go through the texture cache.

// Pair k: texel 2 k = (l, w_k), w_k the quadrature weight of Eq. (10); 2 k + 1 = (v, 0).
layout(binding = LOBE_UNIT_PAIRS) uniform samplerBuffer pairTexels;
// rho_t(l_k, v_k) of the bound page: texel t K + k, RGB (Btf::abrdf's order).
layout(binding = LOBE_UNIT_RHO) uniform samplerBuffer rhoTexels;
// Per item: mu_j (xyz), then xiHat_jn (xyz) with lambda_jn (w), then alpha_n (xy),
// unpacked on the CPU (xi normalised there, in double).
layout(std430, binding = LOBE_BINDING_PARAMS) readonly buffer ItemParams { vec4 itemParams[]; };
// Per item: the texel within the bound page.
layout(std430, binding = LOBE_BINDING_TEXELS) readonly buffer ItemTexels { int itemTexel[]; };

uniform int pairCount;  // K

// This workgroup's item record, copied into private variables once: the model reads
// them in every sample's inner loops, and private copies (registers once the fixed-
// count loops are unrolled) beat a storage-buffer load there, above all on llvmpipe,
// where each such load is a scalar loop over the SIMD lanes (the value-only pass
// measured 6x faster with the copies).
vec4 gMu[LOBE_J];
vec4 gCentre[LOBE_J * LOBE_NP];  // xiHat_jn, lambda_jn
vec2 gAlpha[LOBE_NP];

void loadRecord(int item) {
  int base = item * LOBE_PARAM_STRIDE;
  for (int j = 0; j < LOBE_J; ++j) gMu[j] = itemParams[base + LOBE_PARAM_MU + j];
  for (int i = 0; i < LOBE_J * LOBE_NP; ++i) gCentre[i] = itemParams[base + LOBE_PARAM_CENTRE + i];
  for (int n = 0; n < LOBE_NP; ++n) gAlpha[n] = itemParams[base + LOBE_PARAM_ALPHA + n].xy;
}

vec3 srbfMu(int j) { return gMu[j].xyz; }
vec3 srbfCentreHat(int j, int n) { return gCentre[j * LOBE_NP + n].xyz; }
float srbfLambda(int j, int n) { return gCentre[j * LOBE_NP + n].w; }
vec2 srbfAlpha(int n) { return gAlpha[n]; }

#include "../common/srbf.glsl"

// G_j of Eq. (4) (srbfLobe), set to exactly 0 below exp(-40) = 4.2e-18. Such a lobe
// changes rho^ by less than 4.2e-18 |mu_j|, 2^-34 of what a float resolves at a lobe's
// peak (G = 1, u = 2^-24): nothing a fit or its error can see. But its products with
// residuals, psi and weights fall into the denormal range, which llvmpipe does not
// flush to zero (each such operation takes a microcode assist, as the CPU kernel's
// DenormalsAreZero explains): the full gradient of 256 default-material texels took
// 99.7 ms with the plain lobe, 41.3 ms with this.
const float kNegligibleExponent = -40.0;

float fitLobe(float exponent) {
  return exponent > kNegligibleExponent ? srbfLobe(exponent) : 0.0;
}

// Sample k < K of a texel of the bound page: its directions, weight and measured rho.
struct Sample {
  vec3 l, v;
  float w;
  vec3 rho;
};

Sample loadSample(int k, int texel) {
  vec4 lw = texelFetch(pairTexels, 2 * k);
  Sample s;
  s.l = lw.xyz;
  s.v = texelFetch(pairTexels, 2 * k + 1).xyz;
  s.w = lw.w;
  s.rho = texelFetch(rhoTexels, texel * pairCount + k).xyz;
  return s;
}
