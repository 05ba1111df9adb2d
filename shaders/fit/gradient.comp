// E_err of Eq. (10) and its gradient for a batch of texels (gpu/GlGradientBackend):
// one workgroup per item, LOBE_THREADS threads over the K samples.
//
// Each thread walks the samples k = thread, thread + LOBE_THREADS, ... and keeps
// float partial sums of E and of every requested gradient component in private
// variables, added into private double totals every LOBE_FLUSH_SAMPLES samples; one
// reduction over the threads at the end adds the totals in double through shared
// memory (reduce.glsl). Why not per-sample tables in shared memory, reduced tile by
// tile as the CPU kernel does in L1: on llvmpipe every shared or storage-buffer access
// is a scalar loop over the SIMD lanes, and such tables made the full gradient twice
// as slow as this at the same workgroup size; private sums need no barrier per tile
// on a GPU either.
//
// Per sample, as in the CPU kernel (fit/CpuGradientBackend.cpp): psi_n (Eq. 12),
// the exponents and G_j (Eq. 4), rho^ (Eq. 8/11), r = w (rho^ - rho), E += r . (rho^ -
// rho) (Eq. 10), then dE/d(exponent_j) and from it the lambda, centre (S) and alpha
// sums. The dE/dxi projection lambda (I - xiHat xiHat^T) S / |xi| is left to the CPU,
// in double, once per texel.
//
// Precision (the tests' tolerances rest on this): a float partial adds at most
// LOBE_FLUSH_SAMPLES terms (at most that many ulp of the sum of their |terms|,
// typically a few); everything after that is double.
//
// Which blocks are computed is fixed at compile time (LOBE_WANT_MU / _XI / _LAMBDA /
// _ALPHA); LOBE_OUT_* (from the C++ GradientRow) give where each block's sums go in
// the item's row of LOBE_OUT_STRIDE doubles, E at 0.

layout(local_size_x = LOBE_THREADS) in;

#include "texel.glsl"

#define LOBE_WANT_CENTRE (LOBE_WANT_XI || LOBE_WANT_LAMBDA)
#define LOBE_WANT_NONLINEAR (LOBE_WANT_CENTRE || LOBE_WANT_ALPHA)

layout(std430, binding = LOBE_BINDING_RESULT) writeonly buffer Result { double result[]; };

// This thread's sums: float partials over the last LOBE_FLUSH_SAMPLES samples at most,
// added into double totals by flushPartials().
float pE = 0.0;
double tE = 0.0lf;
#if LOBE_WANT_MU
vec3 pMu[LOBE_J];  // sum r G_j (dE/dmu_j = 2 of that)
dvec3 tMu[LOBE_J];
#endif
#if LOBE_WANT_CENTRE
// Per centre (j, n): x = sum dE/de_j (psi_n . xiHat_jn - 1) (lambda), yzw = S_jn =
// sum dE/de_j psi_n (xi); one vec4 for both halves the code the driver unrolls.
vec4 pCentre[LOBE_J * LOBE_NP];
dvec4 tCentre[LOBE_J * LOBE_NP];
#endif
#if LOBE_WANT_ALPHA
vec2 pAlpha[LOBE_NP];  // sum dE/d(alpha_1n, alpha_2n)
dvec2 tAlpha[LOBE_NP];
#endif

// Adds the float partials into the totals and clears them (clear = true: the totals too).
void flushPartials(bool clear) {
  tE = clear ? 0.0lf : tE + double(pE);
  pE = 0.0;
#if LOBE_WANT_MU
  for (int j = 0; j < LOBE_J; ++j) {
    tMu[j] = clear ? dvec3(0.0lf) : tMu[j] + dvec3(pMu[j]);
    pMu[j] = vec3(0.0);
  }
#endif
#if LOBE_WANT_CENTRE
  for (int i = 0; i < LOBE_J * LOBE_NP; ++i) {
    tCentre[i] = clear ? dvec4(0.0lf) : tCentre[i] + dvec4(pCentre[i]);
    pCentre[i] = vec4(0.0);
  }
#endif
#if LOBE_WANT_ALPHA
  for (int n = 0; n < LOBE_NP; ++n) {
    tAlpha[n] = clear ? dvec2(0.0lf) : tAlpha[n] + dvec2(pAlpha[n]);
    pAlpha[n] = vec2(0.0);
  }
#endif
}

void addSample(Sample smp) {
  vec3 psi[LOBE_NP];
  float invS[LOBE_NP];
  srbfPsiAll(smp.l, smp.v, psi, invS);
  float e[LOBE_J], G[LOBE_J];
  vec3 rhoHat = vec3(0.0);
  for (int j = 0; j < LOBE_J; ++j) {
    e[j] = srbfExponent(j, psi);
    G[j] = fitLobe(e[j]);
    rhoHat += srbfMu(j) * G[j];
  }
  vec3 diff = rhoHat - smp.rho;
  vec3 r = smp.w * diff;
  pE += dot(r, diff);  // Eq. (10)
#if LOBE_WANT_MU || LOBE_WANT_NONLINEAR
#if LOBE_WANT_ALPHA
  vec3 q[LOBE_NP];  // dE/dpsi_n = sum_j dE/de_j lambda_jn xiHat_jn
  for (int n = 0; n < LOBE_NP; ++n) q[n] = vec3(0.0);
#endif
  for (int j = 0; j < LOBE_J; ++j) {
#if LOBE_WANT_MU
    pMu[j] += r * G[j];
#endif
#if LOBE_WANT_NONLINEAR
    // dE/d(exponent_j) = 2 (r . mu_j) G_j, 0 above the cap.
    float RG = srbfExponentGradient(j, r, G[j], e[j]);
    for (int n = 0; n < LOBE_NP; ++n) {
      vec3 xh = srbfCentreHat(j, n);
#if LOBE_WANT_CENTRE
      pCentre[j * LOBE_NP + n] += RG * vec4(dot(psi[n], xh) - 1.0, psi[n]);
#endif
#if LOBE_WANT_ALPHA
      q[n] += (RG * srbfLambda(j, n)) * xh;
#endif
    }
#endif
  }
#if LOBE_WANT_ALPHA
  for (int n = 0; n < LOBE_NP; ++n)
    pAlpha[n] += srbfAlphaGradient(psi[n], invS[n], q[n], smp.l, smp.v);
#endif
#endif
}

#include "reduce.glsl"

void storePartials(int c0, int s) {
  putPartial(0, c0, s, tE);
#if LOBE_WANT_MU
  for (int j = 0; j < LOBE_J; ++j)
    for (int c = 0; c < 3; ++c)  // dE/dmu_jc = 2 sum r_c G_j (an exact scaling)
      putPartial(LOBE_OUT_MU + 3 * j + c, c0, s, 2.0lf * tMu[j][c]);
#endif
#if LOBE_WANT_CENTRE
  for (int i = 0; i < LOBE_J * LOBE_NP; ++i) {
#if LOBE_WANT_LAMBDA
    putPartial(LOBE_OUT_LAMBDA + i, c0, s, tCentre[i].x);
#endif
#if LOBE_WANT_XI
    for (int a = 0; a < 3; ++a) putPartial(LOBE_OUT_S + 3 * i + a, c0, s, tCentre[i][1 + a]);
#endif
  }
#endif
#if LOBE_WANT_ALPHA
  for (int n = 0; n < LOBE_NP; ++n)
    for (int i = 0; i < 2; ++i) putPartial(LOBE_OUT_ALPHA + 2 * n + i, c0, s, tAlpha[n][i]);
#endif
}

void main() {
  int item = int(gl_WorkGroupID.x);
  int s = int(gl_LocalInvocationID.x);
  loadRecord(item);
  int texel = itemTexel[item];
  flushPartials(true);
  int pending = 0;
  for (int k = s; k < pairCount; k += LOBE_THREADS) {
    addSample(loadSample(k, texel));
    if (++pending == LOBE_FLUSH_SAMPLES) {
      flushPartials(false);
      pending = 0;
    }
  }
  flushPartials(false);
  reduceToRow(item * LOBE_OUT_STRIDE, s);
}
