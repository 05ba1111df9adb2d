// The end of a fitting compute shader (fit/gradient.comp, fit/mu_system.comp): the
// sum over the workgroup's threads of each thread's double totals, for the
// components c in [0, LOBE_OUT_STRIDE) of the item's row, written to result[row + c].
// Shared memory holds LOBE_REDUCE_CHUNK components of every thread at a time
// (gpu/GlGradientBackend sizes the chunk to the driver's limit), so any J and Np fit.
//
// The includer defines storePartials, which hands each of its partials to putPartial
// with its component number. Its loops have fixed trip counts and index the partials
// with constants once unrolled: any partial indexed by a run-time value would have to
// live in scratch memory instead of registers, in the hot sample loop too.
void storePartials(int c0, int s);

// Row stride one more than the thread count: the thread summing component c reads
// c * kReduceStride + t, so threads of neighbouring components hit different banks.
const int kReduceStride = LOBE_THREADS + 1;
shared double sPartials[LOBE_REDUCE_CHUNK * kReduceStride];

// Thread s's total v of component c, if c is in the chunk that starts at c0.
void putPartial(int c, int c0, int s, double v) {
  if (c >= c0 && c < c0 + LOBE_REDUCE_CHUNK) sPartials[(c - c0) * kReduceStride + s] = v;
}

void reduceToRow(int row, int s) {
  for (int c0 = 0; c0 < LOBE_OUT_STRIDE; c0 += LOBE_REDUCE_CHUNK) {
    storePartials(c0, s);
    memoryBarrierShared();
    barrier();
    for (int c = s; c < LOBE_REDUCE_CHUNK && c0 + c < LOBE_OUT_STRIDE; c += LOBE_THREADS) {
      double sum = 0.0lf;
      for (int t = 0; t < LOBE_THREADS; ++t) sum += sPartials[c * kReduceStride + t];
      result[row + c0 + c] = sum;
    }
    // The next chunk overwrites the table.
    barrier();
  }
}
