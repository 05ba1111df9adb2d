#pragma once
// The per-channel PCA baseline: for each channel c the T x K matrix M_c (rows = texels, columns =
// direction pairs, the "apparent BRDF" matrix) is approximated by M_c ~ 1 mean_c^T + W_c B_c^T
// with C components. Mean, weights and basis are stored as half floats, like the SRBF model's
// parameters, so the two are compared at equal bytes and equal precision (docs/MODEL.md,
// "Metrics").

#include <cstddef>

#include "lobe/btf/Btf.h"

namespace lobe::baseline {

struct PcaResult {
  int components = 0;  // C actually used (requested C clamped to min(T, K))
  std::size_t bytes = 0;
  double seRatioPercent = 0;
  double psnrDb = 0;
  double compressionRatio = 0;
};

// Stored bytes, as half floats: 3 channels x 2 bytes x (K mean + C*(K basis + T weights)).
std::size_t pcaBytes(int texels, int pairs, int components);
// The largest C >= 0 with pcaBytes(C) <= bytes; 0 when even the mean alone does not fit.
int pcaComponentsForBytes(int texels, int pairs, std::size_t bytes);

// The half-precision approximation with C components per channel. C > min(T, K) is clamped
// (more components cannot lower the error); components with no variance get zero weights.
// Throws lobe::InputError for C < 0, an empty BTF, or factors beyond the half-float range.
lobe::Btf pcaReconstruct(const lobe::Btf& btf, int components);

// pcaReconstruct() measured against the input: SE ratio, PSNR, and the compression ratio
// against the raw data in half floats (Btf::rawBytesHalf, as the SRBF model is measured).
PcaResult evaluatePca(const lobe::Btf& btf, int components);

}  // namespace lobe::baseline
