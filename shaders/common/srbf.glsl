// The one GLSL evaluation of the SRBF model (docs/MODEL.md), included by the gradient
// compute shader (fit/gradient.comp) and the reconstruction fragment shaders
// (render/*.frag). The C++ twins are model/SrbfReference.cpp (double, scalar) and
// fit/CpuGradientBackend.cpp (float, SIMD); tests/gpu checks all three agree.
//
// Compiled per layout: LOBE_J lobes and LOBE_NP variates are #defines, as are the
// numerical guards LOBE_PSI_EPSILON and LOBE_EXPONENT_MAX (from
// model/ModelConstants.h, injected by gpu/ShaderLibrary).
//
// The includer supplies one texel's parameters through these accessors, so the
// same code reads shared memory in a compute shader and filtered textures in a
// fragment shader:

#ifndef SRBF_ACCESSORS_DEFINED  // defined by includers without prototypes (Godot)
vec3 srbfMu(int j);                 // mu_j, RGB
vec3 srbfCentreHat(int j, int n);   // xi_jn / |xi_jn| (unit length)
float srbfLambda(int j, int n);     // lambda_jn
vec2 srbfAlpha(int n);              // (alpha_1n, alpha_2n)
#endif

// Portable across GLSL, HLSL (through the macros of shaders/export/header.hlsl) and
// Godot's shading language (core/export/ShaderGenerator): no one-argument vector
// splats, no GLSL-only built-ins beyond those the HLSL header maps (docs/EXPORT.md).

// Eq. (12) with the continuous guard of ModelConstants.h:
// psi = u / sqrt(|u|^2 + eps^2), u = alpha_1 l + alpha_2 v. invS = 1 / sqrt(...),
// which the alpha gradient needs.
vec3 srbfPsi(vec2 alpha, vec3 l, vec3 v, out float invS) {
  vec3 u = alpha.x * l + alpha.y * v;
  invS = inversesqrt(dot(u, u) + float(LOBE_PSI_EPSILON * LOBE_PSI_EPSILON));
  return u * invS;
}

// All Np transformed directions of one sample.
void srbfPsiAll(vec3 l, vec3 v, out vec3 psi[LOBE_NP], out float invS[LOBE_NP]) {
  for (int n = 0; n < LOBE_NP; ++n) psi[n] = srbfPsi(srbfAlpha(n), l, v, invS[n]);
}

// The exponent of Eq. (4) for lobe j: sum_n lambda_jn (psi_n . xiHat_jn - 1),
// Eq. (1) summed over the variates, never exp(lambda d) followed by a division.
float srbfExponent(int j, vec3 psi[LOBE_NP]) {
  float e = 0.0;
  for (int n = 0; n < LOBE_NP; ++n)
    e += srbfLambda(j, n) * (dot(psi[n], srbfCentreHat(j, n)) - 1.0);
  return e;
}

// G_j of Eq. (4) from its exponent, capped at LOBE_EXPONENT_MAX (negative bandwidths
// make it positive; ModelConstants.h says why the cap keeps the float path finite).
float srbfLobe(float exponent) {
  return exp(min(exponent, float(LOBE_EXPONENT_MAX)));
}

// Above the cap the lobe is constant: no gradient in xi, lambda or alpha.
bool srbfLobeIsLive(float exponent) {
  return exponent <= float(LOBE_EXPONENT_MAX);
}

// rho^(l, v) of Eq. (8)/(11): sum_j mu_j prod_n G(psi_n . xi_jn | lambda_jn).
vec3 srbfEvaluate(vec3 l, vec3 v) {
  vec3 psi[LOBE_NP];
  float invS[LOBE_NP];
  srbfPsiAll(l, v, psi, invS);
  vec3 rhoHat = vec3(0.0, 0.0, 0.0);
  for (int j = 0; j < LOBE_J; ++j) rhoHat += srbfMu(j) * srbfLobe(srbfExponent(j, psi));
  return rhoHat;
}

// Gradient pieces of E_err (Eq. 10) for one sample, with r = w (rho^ - rho):
//
//   dE/dmu_jc       = 2 r_c G_j
//   dE/de_j         = 2 (r . mu_j) G_j             (e_j the exponent; 0 above the cap)
//   dE/dlambda_jn   = dE/de_j (psi_n . xiHat_jn - 1)
//   dE/dxiHat_jn    = dE/de_j lambda_jn psi_n       (projected on the tangent plane
//                                                    of xi and divided by |xi| once
//                                                    per texel, not per sample)
//   dE/dpsi_n       = sum_j dE/de_j lambda_jn xiHat_jn
//   dE/dalpha_n     = (dpsi/du^T dE/dpsi_n) . (l, v), dpsi/du = (I - psi psi^T) / s

float srbfExponentGradient(int j, vec3 r, float G, float exponent) {
  return srbfLobeIsLive(exponent) ? 2.0 * dot(r, srbfMu(j)) * G : 0.0;
}

// dE/d(alpha_1n, alpha_2n) from dE/dpsi_n = q.
vec2 srbfAlphaGradient(vec3 psi, float invS, vec3 q, vec3 l, vec3 v) {
  vec3 dEdU = invS * (q - psi * dot(q, psi));
  return vec2(dot(dEdU, l), dot(dEdU, v));
}
