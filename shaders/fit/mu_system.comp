// The normal equations of the exact mu solve (section 6.2: given the other blocks,
// mu is linear least squares) for a batch of texels (gpu/GlGradientBackend):
//   A = G^T W G (J x J), B = G^T W rho (J x 3), G_kj the lobe products of Eq. (4).
// One workgroup per item; as in fit/gradient.comp each thread keeps float partial
// sums over at most LOBE_FLUSH_SAMPLES of its samples, added into double totals, and
// reduce.glsl adds the threads' totals.
//
// The item's row of doubles (LOBE_OUT_STRIDE of them) holds the upper triangle of A
// row by row (j <= jj), then B row-major; the CPU mirrors the triangle.

layout(local_size_x = LOBE_THREADS) in;

#include "texel.glsl"

layout(std430, binding = LOBE_BINDING_RESULT) writeonly buffer Result { double result[]; };

const int kATerms = LOBE_J * (LOBE_J + 1) / 2;

// Float partials over at most LOBE_FLUSH_SAMPLES samples, and double totals.
float pA[kATerms];  // sum w G_j G_jj, jj >= j
vec3 pB[LOBE_J];    // sum w G_j rho
double tA[kATerms];
dvec3 tB[LOBE_J];

void flushPartials(bool clear) {
  for (int i = 0; i < kATerms; ++i) {
    tA[i] = clear ? 0.0lf : tA[i] + double(pA[i]);
    pA[i] = 0.0;
  }
  for (int j = 0; j < LOBE_J; ++j) {
    tB[j] = clear ? dvec3(0.0lf) : tB[j] + dvec3(pB[j]);
    pB[j] = vec3(0.0);
  }
}

void addSample(Sample smp) {
  vec3 psi[LOBE_NP];
  float invS[LOBE_NP];
  srbfPsiAll(smp.l, smp.v, psi, invS);
  float G[LOBE_J];
  for (int j = 0; j < LOBE_J; ++j) G[j] = fitLobe(srbfExponent(j, psi));
  int a = 0;
  for (int j = 0; j < LOBE_J; ++j) {
    float wG = smp.w * G[j];
    for (int jj = j; jj < LOBE_J; ++jj) pA[a++] += wG * G[jj];
    pB[j] += wG * smp.rho;
  }
}

#include "reduce.glsl"

void storePartials(int c0, int s) {
  for (int i = 0; i < kATerms; ++i) putPartial(i, c0, s, tA[i]);
  for (int j = 0; j < LOBE_J; ++j)
    for (int c = 0; c < 3; ++c) putPartial(kATerms + 3 * j + c, c0, s, tB[j][c]);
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
