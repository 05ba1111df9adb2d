#pragma once
// The N-mode SVD (Tucker) baseline of the paper's Table 2 comparison: the BTF as the 4-mode
// tensor X(view, light, colour, texel) ~ G x_v U_v x_l U_l x_c U_c x_t U_t, with core G
// (Rv x Rl x Rc x Rt) and one factor matrix per mode. Factors and core are stored as half floats,
// like the SRBF model's parameters and the PCA baseline, so all three compare at equal bytes.
//
// Why colour is a mode of its own rather than one 3-mode tensor per channel: the channels of a
// BTF are strongly correlated, and the texel factor (T x Rt numbers) dominates the bytes. Shared
// factors store it once instead of three times, and Rc in {1, 2, 3} lets the rank search spend
// bytes on chroma only where it lowers the error (Rc = 3 with a diagonal-like core contains
// per-channel models that share their factors).
//
// The fit is the HOSVD of the view, light and colour modes with the texel mode fitted last and
// optimally for them (as in the sequentially truncated HOSVD, Vannieuwenhoven et al. 2012), so no
// T x T Gram matrix is ever formed; optionally followed by HOOI sweeps (De Lathauwer et al. 2000).
// After half rounding of U_v, U_l, U_c and G, the texel factor is refitted by least squares on the
// rounded numbers, as the PCA baseline refits its weights.

#include <cstddef>

#include "lobe/btf/Btf.h"

namespace lobe::baseline {

// Multilinear ranks, one per mode. All zero is the empty model (approximation 0, 0 bytes).
struct TuckerRanks {
  int view = 0;
  int light = 0;
  int colour = 0;
  int texel = 0;
  bool operator==(const TuckerRanks&) const = default;
};

struct TensorSettings {
  // HOOI sweeps after the HOSVD; each cannot raise the error before half rounding. None by
  // default: on the 32^2 default sample at the fit's bytes (ranks 32x32x2x32) two sweeps lowered
  // the SE ratio from 5.319 % to 5.309 % and took 2.4 times as long (7.2 s against 3.0 s), and
  // each sweep costs a P x P eigensolve (~20 s at P = 2048) plus four passes over the data.
  int hooiIterations = 0;
  // The largest core slice P = Rv * Rl * Rc that is fitted or searched. The texel step works on
  // a P x P Gram matrix (2048: 32 MB) and the rank search eigensolves principal submatrices of
  // it; beyond ~2048 a core slice costs more bytes per texel rank than it saves on most BTFs.
  int maxCoreSlice = 2048;
};

struct TensorResult {
  TuckerRanks ranks;  // as fitted (requested ranks clamped to the tensor's dimensions)
  std::size_t bytes = 0;
  double seRatioPercent = 0;
  double psnrDb = 0;
  double compressionRatio = 0;
};

// Stored bytes, as half floats: 2 x (V Rv + L Rl + 3 Rc + T Rt + Rv Rl Rc Rt).
std::size_t tensorBytes(int texels, int views, int lights, const TuckerRanks& ranks);

// Ranks within the tensor's dimensions: Rv <= V, Rl <= L, Rc <= 3, Rt <= min(T, Rv Rl Rc) (a
// larger rank cannot lower the error); any zero rank gives the empty model. Throws InputError for
// a negative rank or an empty BTF.
TuckerRanks clampTuckerRanks(const lobe::Btf& btf, TuckerRanks ranks);

// The ranks with the lowest error whose tensorBytes() fit the budget. Searched exactly (before
// half rounding) over a grid of (Rv, Rl, Rc), each with the largest Rt that fits, by branch and
// bound on Ky Fan bounds of the projected tensor's Gram matrix; see TensorBaseline.cpp. The
// empty model when nothing fits.
TuckerRanks tensorRanksForBytes(const lobe::Btf& btf, std::size_t bytes,
                                const TensorSettings& settings = {});

// The half-precision approximation at the given ranks (clamped). Throws InputError for an empty
// BTF, a core slice beyond settings.maxCoreSlice, or numbers beyond the half-float range.
lobe::Btf tensorReconstruct(const lobe::Btf& btf, const TuckerRanks& ranks,
                            const TensorSettings& settings = {});

// tensorReconstruct() measured against the input: SE ratio, PSNR, compression ratio against the
// raw data in half floats (Btf::rawBytesHalf).
TensorResult evaluateTensor(const lobe::Btf& btf, const TuckerRanks& ranks,
                            const TensorSettings& settings = {});

// tensorRanksForBytes() then evaluateTensor(), sharing the first pass over the data.
TensorResult evaluateTensorForBytes(const lobe::Btf& btf, std::size_t bytes,
                                    const TensorSettings& settings = {});

}  // namespace lobe::baseline
