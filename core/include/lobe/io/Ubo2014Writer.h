#pragma once
// Writes Bonn UBO2014 `.btf` files (docs/FORMATS.md, "Bonn UBO2014 .btf") for
// tests, `lobe sample --layout btf` and benchmarks: DFMF from an in-memory
// BTF (truncated SVD per YUV channel) or from given factors, plus FMF and BDI
// files from given factors or values. Files are written to `path.tmp` and
// renamed into place when complete. The layout choices (row order, BDI
// element order, cosine flag) are the reader's, documented at the top of
// core/src/io/Ubo2014Reader.cpp.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "lobe/btf/Sampling.h"

namespace lobe {
class Btf;
}

namespace lobe::io {

// One factorised matrix of a UBO2014 file, M ~= U SxV^T (docs/FORMATS.md 6): U is
// rows x k and SxV cols x k, both row major. rows = nL nV (DFMF) or 3 nL nV
// (FMF, channel fastest); cols = W H, row y W + x.
struct Ubo2014Factor {
  int k = 0;
  std::vector<float> S;    // k singular values (informational); empty writes zeros
  std::vector<float> U;    // rows x k
  std::vector<float> SxV;  // cols x k; unused when sxvRows is set
  // Streams SxV instead: fills rows [row0, row0 + count) as count x k floats,
  // so a large file is written without holding its SxV.
  std::function<void(std::size_t row0, std::size_t count, float* out)> sxvRows;
};

struct Ubo2014WriteOptions {
  enum class Layout { Dfmf, Fmf12, Fmf06 };
  Layout layout = Layout::Dfmf;  // writeUbo2014FmfFactors: Fmf12 or Fmf06; ignored for DFMF
  int scalarSize = 2;            // 2 half, 4 float, 8 double
  bool cosineFlag = true;        // the values include cos theta_l (our convention)
  int metaVersion = 3;           // 1..4; 4 also writes channel names
  bool rotationBlock = true;     // FMF06 only: "!FMF06FCR" (true) or "!FMF06FC"
  std::uint32_t rotationCount = 0;
  std::array<float, 3> colourMean{0.0f, 0.0f, 0.0f};  // DFMF colour model 3 (PCA)
  std::array<float, 9> colourMatrix{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::uint32_t dynamicRangeMethod = 0;  // FMF12: non-zero means values are log(v + eps)
  bool heightMap = false;                // FMF12: writes a W x H half height map of zeros
};

// The factors a DFMF file holds, rounded to its scalar size as the reader
// sees them: channels Y, U, V of colour model 1.
struct Ubo2014Dfmf {
  int width = 0, height = 0;
  Sampling sampling;
  int scalarSize = 2;
  std::array<Ubo2014Factor, 3> channels;

  // Linear RGB of texel t (= y W + x, SxV row t) and pair k: the float
  // products sum_j U[k][j] SxV[t][j] of the stored factors, YUV undone.
  std::array<float, 3> rgb(int texel, int pair) const;
};

// Factorises btf: linear RGB -> YUV (the inverse of the reader's YUV
// matrix), then a rank-`components` truncated SVD of each channel's K x W H
// matrix by a randomized range finder (memory O((K + W H) components)).
// components is clamped to min(K, W H). Factors are half unless one exceeds
// half's range, then float. Throws InputError for an empty BTF or
// components < 1.
Ubo2014Dfmf factoriseUbo2014Dfmf(const lobe::Btf& btf, int components);

// Writes `!DFMF08FCR`, version-3 meta with the cosine flag set, colour model
// 1 (YUV), the factors of factoriseUbo2014Dfmf; returns what was stored.
Ubo2014Dfmf writeUbo2014Dfmf(const std::string& path, const lobe::Btf& btf, int components);

// Writes `!DFMF08FCR` from given per-channel factors (rows nL nV, cols W H)
// in `colourModel` (docs/FORMATS.md 7). Throws InputError for sizes that do not
// fit, and for values the scalar size cannot hold; WorkError for I/O.
void writeUbo2014DfmfFactors(const std::string& path, int width, int height,
                             const Sampling& sampling, const std::array<Ubo2014Factor, 3>& channels,
                             int colourModel, const Ubo2014WriteOptions& options = {});

// Writes `!FMF12FCER` or `!FMF06FC[R]` (options.layout) from one factor with
// rows 3 nL nV (channel fastest) and cols W H.
void writeUbo2014FmfFactors(const std::string& path, int width, int height,
                            const Sampling& sampling, const Ubo2014Factor& factor,
                            const Ubo2014WriteOptions& options);

struct Ubo2014BdiOptions {
  int scanLinesPerChunk = 4;
  bool cosineFlag = true;
  int metaVersion = 3;
  // Empty: every texel is stored (compression 0). Otherwise W H bytes, and
  // only texels with a non-zero byte are stored (compression 2, sparse).
  std::vector<std::uint8_t> mask;
};

// Writes `!BDIF06R2!` with the values of btf as halves.
void writeUbo2014Bdi(const std::string& path, const lobe::Btf& btf,
                     const Ubo2014BdiOptions& options = {});

// v as a file of this scalar size stores it (half rounding for 2).
float roundToScalar(float v, int scalarSize);

}  // namespace lobe::io
