#pragma once
// The project's own BTF store (`.lbtf`): one file holding a Btf exactly as the
// fitter sees it: size, sampling, quadrature weights and texel-major data.
//
// Format, all little endian, no padding:
//
//   offset  type              field
//   0       char[8]           magic "LOBEBTF1"
//   8       u32               version, 1
//   12      u32               scalar size: 2 (IEEE half) or 4 (IEEE float)
//   16      u32               width  W  (1 .. 65536)
//   20      u32               height H  (1 .. 65536)
//   24      u32               nL, lights (1 .. 65536)
//   28      u32               nV, views  (1 .. 65536)
//   32      f64[2 (nL + nV)]  (thetaDeg, phiDeg) of each light, then each view
//   ...     u32               hasWeights, 0 or 1
//   ...     f32[K]            quadrature weights w_k, K = nL nV (only if hasWeights)
//   ...     scalar[W H K 3]   values, texel-major: texel t = y W + x, then pair
//                             k = v nL + l (light fastest), then R, G, B
//
// The file ends right after the values. Direction vectors are rebuilt with
// Direction::fromDegrees. Half keeps 11 significant bits, which is the
// paper's storage precision (section 7.1); writeNative falls back to float
// when a value is outside half's normal range, so HDR data is not clipped or
// flushed to zero.

#include <string>

#include "lobe/btf/Btf.h"

namespace lobe::io {

// Writes `path` atomically (to path + ".tmp", then renamed over `path`).
// Picks scalar size 4 if any |value| > 65504 or any nonzero |value| < 2^-14,
// otherwise 2. Throws lobe::InputError if the BTF is empty or holds a
// non-finite value, lobe::WorkError if the file cannot be written.
void writeNative(const std::string& path, const lobe::Btf& btf);

// Reads and validates a store; throws lobe::InputError("<path>: <problem>")
// for a missing, truncated, oversized or malformed file (the message names the
// byte offset and the field). The result's name is `path`.
lobe::Btf readNative(const std::string& path);

// True if `path` is a readable file that starts with the magic.
bool looksLikeNative(const std::string& path);

}  // namespace lobe::io
