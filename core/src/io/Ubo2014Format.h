#pragma once
// The Bonn UBO2014 `.btf` format (docs/FORMATS.md, "Bonn UBO2014 .btf"): the
// signatures, the header every layout shares (meta block, angles, texture size,
// rotations) and the factorised matrices, parsed with a ByteCursor that names
// the field and byte of any error. The sources that decode them, and the
// choices where the format leaves room, are in Ubo2014Reader.cpp; the colour
// models in Ubo2014ColourModels.h.

#include <Imath/half.h>

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

#include "lobe/btf/Sampling.h"
#include "lobe/util/ByteCursor.h"

namespace lobe::io::ubo2014 {

using MatrixRf = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

enum class Layout { Dfmf, Fmf12, Fmf06, Bdi, Pvf };

struct SignatureInfo {
  std::string_view text;
  Layout layout;
  bool rotations;  // a rotation block follows the texture size
  const char* format;
};

// The signature that `bytes` start with, or nullptr.
const SignatureInfo* matchSignature(std::span<const std::uint8_t> bytes);

inline std::string str(std::uint64_t v) {
  return std::to_string(v);
}

// count x k scalars of `scalarSize` bytes, or UINT64_MAX where that overflows
// (which then fails every "enough bytes left" check).
std::uint64_t scalarBytes(std::uint64_t count, std::uint64_t k, std::uint64_t scalarSize);

inline float halfToFloat(std::uint16_t bits) {
  Imath::half h;
  h.setBits(bits);
  return float(h);
}

// ---- Common header (docs/FORMATS.md 2-5) ----

struct Meta {
  std::uint32_t version = 0;
  bool cosineFlag = false;
  std::uint32_t channels = 3;
};

Meta readMeta(ByteCursor& c);

// The view and light directions (every view must hold view 0's light list).
Sampling readSampling(ByteCursor& c);

// A width or height: 1..INT_MAX.
std::uint32_t readExtent(ByteCursor& c, const char* what);

void skipRotations(ByteCursor& c);

// One factorised matrix M ~= U SxV^T (docs/FORMATS.md 6, 8).
struct Factor {
  int scalarSize = 4;
  Eigen::Index k = 0;
  std::uint64_t rows = 0, cols = 0;
  std::uint64_t sxvAt = 0;  // byte offset of SxV in the file
  const std::uint8_t* sxv = nullptr;
  MatrixRf U;  // rows x k, converted once: it is small and read by every call
};

// Reads S, U and SxV after their sizes are known. Both matrix sizes are
// checked against the remaining bytes before either is touched.
void readFactorBody(ByteCursor& c, const std::string& label, Factor& f);

// The component count and the matrix sizes, which must be `rows` x `cols`.
void readFactorSizes(ByteCursor& c, const std::string& label, Factor& f, std::uint64_t rows,
                     const std::string& rowsMeaning, std::uint64_t cols);

// 2 (half), 4 (float) or 8 (double).
int readScalarSize(ByteCursor& c, const std::string& label);

}  // namespace lobe::io::ubo2014
