// The Bonn UBO2014 `.btf` reader (docs/FORMATS.md, "Bonn UBO2014 .btf"): DFMF,
// FMF12, FMF06 and BDI files, memory mapped and decoded on demand.
//
// Choices where docs/FORMATS.md and the public readers (btflib's MATLAB reader by
// the format's authors, pysmtb's Python reader) leave room. Unconfirmed ones
// are marked; none has been checked against a real UBO2014 file here.
//   - Row order: SxV row y W + x is image row y, top first (ReadOptions::
//     flipRows = false), as btflib's decode_dfmf_texture reshapes it; no
//     public reader flips. flipRows = true reads file row H-1-y as row y.
//   - RGB scale: the meta block's f32[3] RGB scale is read and NOT applied.
//     Neither btflib nor pysmtb multiplies by it, so our values match theirs
//     (unconfirmed what it is for; it is reported in no output).
//   - Cosine: our convention is values WITH cos theta_l (BtfSource.h).
//     btflib divides by cos theta_l when the flag is set; we keep such values
//     as stored, and multiply by cos theta_l (the light's z) when the flag is
//     clear and ReadOptions::includeCosine is set.
//   - Colour models, undone as btflib's undecorrelate does, eps = 1e-5 (its
//     default drr_eps; pysmtb's dynamic_range_eps): 0 RGB; 1 YUV with the
//     docs/FORMATS.md matrix; 3 PCA rgb = v M + mean with v a row vector and M the
//     f32[9] read row major, M[i][j] = f32[3 i + j] (btflib reads it with
//     fread_matrix; its element order is unconfirmed); 4 YCoCg with btflib's
//     rows [1, 1, -1], [1, 0, 1], [1, -1, -1]; 9, 10, 11 Y log variants and
//     12 log RGB as btflib. 2 Lab: btflib calls MATLAB's lab2srgb, which
//     returns gamma-encoded sRGB; our values are linear radiance, so we decode
//     CIE L*a*b* (L in 0..100) to XYZ with the D65 white and then to LINEAR
//     sRGB (IEC 61966-2-1 matrix) - unconfirmed. 5, 6 (spectral) and unknown
//     models are refused.
//   - FMF: U rows are (v nL + l) nC + c (channel fastest, docs/FORMATS.md 8). Of
//     the two component counts the second one is used, as btflib does; a
//     differing first one is a warning. A dynamic-range-reduction method other
//     than 0 is undone with exp(v) - eps (btflib's restore_dynamic_range). The
//     height map is skipped; header version 3 and above is refused.
//   - BDI: "[c, l, v, x, y]" is read first index fastest (the MATLAB order:
//     btflib's decode_bdi_abrdf reshapes one ABRDF as [nC, nL, nV] and numbers
//     ABRDFs x fastest), so an ABRDF is K x 3 halves, pair k = v nL + l, RGB
//     interleaved: our texel-major layout. A chunk holds W x scan-lines
//     ABRDFs in storage order, the last one fewer. Compression 0 stores every
//     texel (the mask is ignored); 2 (sparse) stores only texels whose mask
//     byte is non-zero, in texel order, and the others read as zero (as in
//     btflib), with a warning; 1 (bzip) is refused: bzip2 is not a dependency
//     of lobe::core. The rotation block follows the mask for "!BDIF06R2!"
//     (btflib reads it there).
//   - Views must all hold the same light list (same nL, directions within
//     1e-5 rad), because Sampling keeps one light list for all views.
//   - Bytes after the last channel or chunk are a warning, not an error.
//   - Only 3-channel (RGB) files are read; non-finite factors or decoded
//     values are an InputError (U when opening, SxV and values on decode).

#include <sys/stat.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <span>
#include <string_view>
#include <vector>

#include "Ubo2014ColourModels.h"
#include "Ubo2014Format.h"
#include "lobe/io/BtfSource.h"
#include "lobe/util/ByteCursor.h"
#include "lobe/util/Error.h"
#include "lobe/util/Hash.h"
#include "lobe/util/MappedFile.h"

namespace lobe::io::ubo2014 {
namespace {

// A block of products, kTexelBlock texels x kPairBlock pairs x 3 channels
// of floats, is 768 KiB: it stays in L2 while the colour model is undone.
constexpr std::uint64_t kTexelBlock = 256;
constexpr Eigen::Index kPairBlock = 256;
// readPair decodes this many texels per product (one U row against SxV rows).
constexpr std::uint64_t kPairTexelBlock = 4096;

// ---- Sources ----

class Ubo2014Source : public BtfSource {
 public:
  bool pairMajor() const override { return false; }
  std::uint64_t signature() const override { return signature_; }

 protected:
  Ubo2014Source(const SignatureInfo& sig, std::span<const std::uint8_t> bytes, std::string name,
                const ReadOptions& options, MappedFile file, std::uint64_t signature)
      : file_(std::move(file)), bytes_(bytes), options_(options), signature_(signature) {
    format_ = sig.format;
    path_ = std::move(name);
  }

  // The header every layout shares (docs/FORMATS.md 1-4): signature, meta block,
  // sampling and texture size, which it checks and stores.
  Meta readCommonHeader(ByteCursor& c, const SignatureInfo& sig) {
    c.seek(sig.text.size());
    const Meta meta = readMeta(c);
    sampling_ = readSampling(c);
    width_ = int(readExtent(c, "width"));
    height_ = int(readExtent(c, "height"));
    if (std::uint64_t(width_) * std::uint64_t(height_) > std::uint64_t(INT_MAX))
      c.fail("texture of " + str(width_) + " x " + str(height_) + " texels is too large");
    return meta;
  }

  // Common to every layout once the sampling is known.
  void setCosine(bool cosineFlag) {
    cosineScale_.assign(std::size_t(pairCount()), 1.0f);
    if (!cosineFlag && options_.includeCosine)
      for (int k = 0; k < pairCount(); ++k)
        cosineScale_[std::size_t(k)] = float(sampling_.light(k).w.z());
  }

  // The file row that holds image row y.
  std::uint64_t fileRow(int y) const {
    return std::uint64_t(options_.flipRows ? height_ - 1 - y : y);
  }

  void checkBand(int y0, int rows) const {
    if (y0 < 0 || rows < 0 || y0 + rows > height_)
      throw InputError(path_ + ": texel rows " + std::to_string(y0) + " + " + std::to_string(rows) +
                       " are outside the image's " + std::to_string(height_) + " rows");
  }
  void checkPair(int k) const {
    if (k < 0 || k >= pairCount())
      throw InputError(path_ + ": pair " + std::to_string(k) + " is outside 0.." +
                       std::to_string(pairCount() - 1));
  }
  [[noreturn]] void failDecoded(std::uint64_t fileTexel, const char* what) const {
    throw InputError(path_ + ": " + what + " at texel " + str(fileTexel) + " (x " +
                     str(fileTexel % std::uint64_t(width_)) + ", file row " +
                     str(fileTexel / std::uint64_t(width_)) + ")");
  }

  MappedFile file_;  // keeps bytes_ mapped (empty for openUbo2014Bytes)
  std::span<const std::uint8_t> bytes_;
  ReadOptions options_;
  std::uint64_t signature_ = 0;
  std::vector<float> cosineScale_;  // per pair: 1, or cos theta_l to add the cosine
};
class FactorisedSource final : public Ubo2014Source {
 public:
  FactorisedSource(const SignatureInfo& sig, std::span<const std::uint8_t> bytes, std::string name,
                   const ReadOptions& options, MappedFile file, std::uint64_t signature)
      : Ubo2014Source(sig, bytes, std::move(name), options, std::move(file), signature) {
    ByteCursor c(bytes_, path_);
    const Meta meta = readCommonHeader(c, sig);
    if (sig.rotations) skipRotations(c);
    const std::uint64_t K = std::uint64_t(pairCount());
    const std::uint64_t texels = std::uint64_t(texelCount());
    if (sig.layout == Layout::Dfmf)
      readDfmf(c, K, texels);
    else
      readFmf(c, sig.layout, K, texels);
    if (!c.atEnd())
      warnings_.push_back(path_ + ": " + str(c.remaining()) +
                          " unexpected bytes after the data (from byte " + str(c.position()) +
                          ") were ignored");
    setCosine(meta.cosineFlag);
  }

  void readTexelRows(int y0, int rows, float* out) const override {
    checkBand(y0, rows);
    // The band's SxV rows are read once, in order: ask for them ahead.
    const std::uint64_t fileRow0 =
        options_.flipRows ? std::uint64_t(height_ - y0 - rows) : std::uint64_t(y0);
    for (const Factor& f : factors_) {
      const std::uint64_t rowBytes = std::uint64_t(f.k) * std::uint64_t(f.scalarSize);
      file_.willNeed(std::size_t(f.sxvAt + fileRow0 * std::uint64_t(width_) * rowBytes),
                     std::size_t(std::uint64_t(rows) * std::uint64_t(width_) * rowBytes));
    }
    withUndo(colour_, [&](auto undo) { decodeRows(y0, rows, out, undo); });
  }

  void readPair(int k, float* rgb) const override {
    checkPair(k);
    withUndo(colour_, [&](auto undo) { decodePair(k, rgb, undo); });
  }

 private:
  // Channel c of (texel i, pair j) of a block of products lies at
  // base[c][i * rowStride + j * colStride]: planar for DFMF (a product per
  // channel), interleaved for FMF (one product whose rows hold the channels).
  struct Block {
    std::array<const float*, 3> base;
    Eigen::Index rowStride, colStride;
  };

  // SxV rows x U rows [p0, p0 + m) for every factor, into `product`.
  Block multiply(const std::vector<MatrixRf>& sxv, Eigen::Index p0, Eigen::Index m,
                 std::array<MatrixRf, 3>& product) const {
    if (dfmf_) {
      for (std::size_t ch = 0; ch < 3; ++ch)
        product[ch].noalias() = sxv[ch] * factors_[ch].U.middleRows(p0, m).transpose();
      return {{product[0].data(), product[1].data(), product[2].data()}, m, 1};
    }
    product[0].noalias() = sxv[0] * factors_[0].U.middleRows(3 * p0, 3 * m).transpose();
    const float* p = product[0].data();
    return {{p, p + 1, p + 2}, 3 * m, 3};
  }

  // The image texel (x, y) that file texel t shows.
  std::uint64_t imageTexel(std::uint64_t fileTexel) const {
    const std::uint64_t W = std::uint64_t(width_);
    const std::uint64_t fy = fileTexel / W, x = fileTexel % W;
    return (options_.flipRows ? std::uint64_t(height_) - 1 - fy : fy) * W + x;
  }

  // One pass per block: gather the channels, undo the colour model, add the
  // cosine, store, and note the first non-finite value (thrown after the block).
  template <class Undo>
  void decodeRows(int y0, int rows, float* out, Undo undo) const {
    const std::uint64_t W = std::uint64_t(width_);
    const Eigen::Index K = pairCount();
    const std::size_t stride = std::size_t(K) * 3;
    // The band's file rows are contiguous, in reverse order when flipped.
    const std::uint64_t fileRow0 =
        options_.flipRows ? std::uint64_t(height_ - y0 - rows) : std::uint64_t(y0);
    const std::uint64_t t0 = fileRow0 * W, tEnd = t0 + std::uint64_t(rows) * W;
    const std::uint64_t outTexel0 = std::uint64_t(y0) * W;
    std::vector<MatrixRf> sxv(factors_.size());
    std::array<MatrixRf, 3> product;
    for (std::uint64_t tb = t0; tb < tEnd; tb += kTexelBlock) {
      const Eigen::Index n = Eigen::Index(std::min(kTexelBlock, tEnd - tb));
      for (std::size_t f = 0; f < factors_.size(); ++f) loadSxV(factors_[f], tb, n, sxv[f]);
      for (Eigen::Index p0 = 0; p0 < K; p0 += kPairBlock) {
        const Eigen::Index m = std::min(kPairBlock, K - p0);
        const Block b = multiply(sxv, p0, m, product);
        const float* cosine = cosineScale_.data() + p0;
        std::uint64_t bad = kNoTexel;
        for (Eigen::Index i = 0; i < n; ++i) {
          const std::uint64_t fileTexel = tb + std::uint64_t(i);
          float* dst =
              out + std::size_t(imageTexel(fileTexel) - outTexel0) * stride + std::size_t(p0) * 3;
          const Eigen::Index row = i * b.rowStride;
          bool finite = true;
          for (Eigen::Index j = 0; j < m; ++j) {
            const Eigen::Index at = row + j * b.colStride;
            float v[3] = {b.base[0][at], b.base[1][at], b.base[2][at]};
            undo(v);
            for (int ch = 0; ch < 3; ++ch) {
              dst[3 * j + ch] = v[ch] * cosine[j];
              finite &= std::isfinite(dst[3 * j + ch]);
            }
          }
          if (!finite && bad == kNoTexel) bad = fileTexel;
        }
        if (bad != kNoTexel) failDecoded(bad, "a decoded value is not finite");
      }
    }
  }

  template <class Undo>
  void decodePair(int k, float* rgb, Undo undo) const {
    const std::uint64_t T = std::uint64_t(texelCount());
    std::vector<MatrixRf> sxv(factors_.size());
    std::array<MatrixRf, 3> product;
    const float cosine = cosineScale_[std::size_t(k)];
    for (std::uint64_t tb = 0; tb < T; tb += kPairTexelBlock) {
      const Eigen::Index n = Eigen::Index(std::min(kPairTexelBlock, T - tb));
      for (std::size_t f = 0; f < factors_.size(); ++f) loadSxV(factors_[f], tb, n, sxv[f]);
      const Block b = multiply(sxv, k, 1, product);
      std::uint64_t bad = kNoTexel;
      for (Eigen::Index i = 0; i < n; ++i) {
        const std::uint64_t fileTexel = tb + std::uint64_t(i);
        float* dst = rgb + std::size_t(imageTexel(fileTexel)) * 3;
        const Eigen::Index at = i * b.rowStride;
        float v[3] = {b.base[0][at], b.base[1][at], b.base[2][at]};
        undo(v);
        bool finite = true;
        for (int ch = 0; ch < 3; ++ch) {
          dst[ch] = v[ch] * cosine;
          finite &= std::isfinite(dst[ch]);
        }
        if (!finite && bad == kNoTexel) bad = fileTexel;
      }
      if (bad != kNoTexel) failDecoded(bad, "a decoded value is not finite");
    }
  }

  void readDfmf(ByteCursor& c, std::uint64_t K, std::uint64_t texels) {
    dfmf_ = true;
    c.u32("maximum component count");  // informational
    const std::uint64_t modelAt = c.position();
    colour_.model = c.i32("colour model");
    if (!supportedColourModel(colour_.model))
      c.fail("colour model " + std::to_string(colour_.model) +
                 " is not supported (0 RGB, 1 YUV, 2 Lab, 3 PCA, 4 YCoCg, 9-12 log models are)",
             modelAt);
    for (float& m : colour_.mean) m = c.f32("colour mean");
    for (float& m : colour_.matrix) m = c.f32("colour matrix");
    factors_.resize(3);
    for (int ch = 0; ch < 3; ++ch) {
      const std::string label = "channel " + std::to_string(ch);
      Factor& f = factors_[std::size_t(ch)];
      f.scalarSize = readScalarSize(c, label);
      readFactorSizes(c, label, f, K, "nL nV", texels);
      readFactorBody(c, label, f);
    }
  }

  void readFmf(ByteCursor& c, Layout layout, std::uint64_t K, std::uint64_t texels) {
    if (layout == Layout::Fmf12) {
      const std::uint64_t at = c.position();
      const int headerVersion = c.u8("FMF header version");
      if (headerVersion >= 3)
        c.fail(
            "FMF header version " + std::to_string(headerVersion) + " is not supported (0-2 are)",
            at);
      // Undoing a reduced dynamic range, exp(v) - eps per channel, is exactly
      // undoing colour model 12 (log RGB); FMF has no colour model otherwise.
      if (headerVersion >= 1 && c.u32("dynamic range reduction method") != 0) colour_.model = 12;
      if (headerVersion >= 2) {
        const std::uint32_t w = c.u32("height map width");
        const std::uint32_t h = c.u32("height map height");
        c.take(scalarBytes(w, h, 2), "height map");
      }
    }
    const std::uint32_t firstK = c.u32("component count");
    Factor f;
    f.scalarSize = readScalarSize(c, "FMF");
    readFactorSizes(c, "FMF", f, 3 * K, "nC nL nV", texels);
    if (std::uint64_t(firstK) != std::uint64_t(f.k))
      warnings_.push_back(path_ + ": the FMF component counts disagree (" + str(firstK) + " and " +
                          str(std::uint64_t(f.k)) + "); the second is used");
    readFactorBody(c, "FMF", f);
    factors_.push_back(std::move(f));
  }

  // SxV rows [row0, row0 + n) as floats (n x k).
  void loadSxV(const Factor& f, std::uint64_t row0, Eigen::Index n, MatrixRf& out) const {
    out.resize(n, f.k);
    const std::size_t count = std::size_t(n) * std::size_t(f.k);
    const std::size_t s = std::size_t(f.scalarSize);
    const std::uint8_t* src = f.sxv + std::size_t(row0) * std::size_t(f.k) * s;
    float* dst = out.data();
    bool finite = true;
    if (s == 2) {
      for (std::size_t i = 0; i < count; ++i) {
        const std::uint16_t bits = ByteCursor::load16(src + 2 * i);
        finite &= (bits & 0x7c00) != 0x7c00;  // exponent all ones: inf or NaN
        dst[i] = halfToFloat(bits);
      }
    } else if (s == 4) {
      std::memcpy(dst, src, count * 4);
      for (std::size_t i = 0; i < count; ++i) finite &= std::isfinite(dst[i]);
    } else {
      for (std::size_t i = 0; i < count; ++i) {
        double d;
        std::memcpy(&d, src + 8 * i, 8);
        dst[i] = float(d);
        finite &= std::isfinite(dst[i]);
      }
    }
    if (!finite) {
      const std::size_t bad = std::size_t(
          std::find_if(dst, dst + count, [](float v) { return !std::isfinite(v); }) - dst);
      throw InputError(path_ + ": SxV holds a non-finite value at byte " +
                       str(f.sxvAt + (std::size_t(row0) * std::size_t(f.k)) * s + bad * s) +
                       " (texel " + str(row0 + bad / std::size_t(f.k)) + ")");
    }
  }

  static constexpr std::uint64_t kNoTexel = std::numeric_limits<std::uint64_t>::max();

  bool dfmf_ = false;
  ColourModel colour_;
  std::vector<Factor> factors_;
};

// BDI: uncompressed ABRDF chunks (docs/FORMATS.md 9).
class BdiSource final : public Ubo2014Source {
 public:
  BdiSource(const SignatureInfo& sig, std::span<const std::uint8_t> bytes, std::string name,
            const ReadOptions& options, MappedFile file, std::uint64_t signature)
      : Ubo2014Source(sig, bytes, std::move(name), options, std::move(file), signature) {
    ByteCursor c(bytes_, path_);
    const Meta meta = readCommonHeader(c, sig);
    const std::uint64_t T = std::uint64_t(width_) * std::uint64_t(height_);
    const std::uint64_t linesAt = c.position();
    const std::uint32_t scanLines = c.u32("scan lines per chunk");
    if (scanLines == 0) c.fail("0 scan lines per chunk", linesAt);
    const std::uint64_t compressionAt = c.position();
    const int compression = c.u8("compression");
    if (compression == 1)
      c.fail("bzip-compressed chunks are not supported (compression 1)", compressionAt);
    if (compression != 0 && compression != 2)
      c.fail("unknown compression " + std::to_string(compression) + " (0 none, 1 bzip, 2 sparse)",
             compressionAt);
    const std::uint8_t* mask = c.take(T, "texel mask");
    skipRotations(c);

    std::uint64_t stored = T;
    if (compression == 2) {
      storage_.resize(std::size_t(T));
      stored = 0;
      for (std::uint64_t t = 0; t < T; ++t)
        storage_[std::size_t(t)] = mask[t] ? std::uint32_t(stored++) : kMissing;
      if (stored < T)
        warnings_.push_back(path_ + ": " + str(T - stored) + " of " + str(T) +
                            " texels are masked out of the sparse file and read as zero");
    }
    abrdfBytes_ = std::uint64_t(pairCount()) * 3 * 2;
    perChunk_ = std::uint64_t(width_) * scanLines;
    const std::uint64_t chunks = (stored + perChunk_ - 1) / perChunk_;
    c.need(chunks * 4, "chunk sizes");  // each chunk starts with a u32
    chunkData_.reserve(std::size_t(chunks));
    for (std::uint64_t i = 0; i < chunks; ++i) {
      const std::uint64_t count = std::min(perChunk_, stored - i * perChunk_);
      const std::uint64_t expected = scalarBytes(count, abrdfBytes_, 1);
      const std::uint64_t at = c.position();
      const std::uint32_t size = c.u32("chunk " + str(i) + " byte size");
      if (size != expected)
        c.fail("chunk " + str(i) + " holds " + str(size) + " bytes; " + str(count) + " ABRDFs of " +
                   str(pairCount()) + " x 3 halves need " + str(expected),
               at);
      chunkData_.push_back(c.position());
      c.take(size, "chunk " + str(i));
    }
    if (!c.atEnd())
      warnings_.push_back(path_ + ": " + str(c.remaining()) +
                          " unexpected bytes after the last chunk (from byte " + str(c.position()) +
                          ") were ignored");
    setCosine(meta.cosineFlag);
  }

  void readTexelRows(int y0, int rows, float* out) const override {
    checkBand(y0, rows);
    const std::size_t stride = std::size_t(pairCount()) * 3;
    for (int y = y0; y < y0 + rows; ++y)
      for (int x = 0; x < width_; ++x) {
        const std::uint64_t fileTexel = fileRow(y) * std::uint64_t(width_) + std::uint64_t(x);
        float* dst = out + (std::size_t(y - y0) * std::size_t(width_) + std::size_t(x)) * stride;
        const std::uint8_t* src = abrdf(fileTexel);
        if (src == nullptr) {
          std::fill(dst, dst + stride, 0.0f);
          continue;
        }
        bool finite = true;
        for (std::size_t k = 0; k < std::size_t(pairCount()); ++k)
          for (std::size_t ch = 0; ch < 3; ++ch) {
            const std::uint16_t bits = ByteCursor::load16(src + 2 * (3 * k + ch));
            finite &= (bits & 0x7c00) != 0x7c00;
            dst[3 * k + ch] = halfToFloat(bits) * cosineScale_[k];
          }
        if (!finite) failDecoded(fileTexel, "a stored value is not finite");
      }
  }

  void readPair(int k, float* rgb) const override {
    checkPair(k);
    const float cs = cosineScale_[std::size_t(k)];
    for (int y = 0; y < height_; ++y)
      for (int x = 0; x < width_; ++x) {
        const std::uint64_t fileTexel = fileRow(y) * std::uint64_t(width_) + std::uint64_t(x);
        float* dst = rgb + (std::size_t(y) * std::size_t(width_) + std::size_t(x)) * 3;
        const std::uint8_t* src = abrdf(fileTexel);
        if (src == nullptr) {
          std::fill(dst, dst + 3, 0.0f);
          continue;
        }
        bool finite = true;
        for (std::size_t ch = 0; ch < 3; ++ch) {
          const std::uint16_t bits = ByteCursor::load16(src + 2 * (3 * std::size_t(k) + ch));
          finite &= (bits & 0x7c00) != 0x7c00;
          dst[ch] = halfToFloat(bits) * cs;
        }
        if (!finite) failDecoded(fileTexel, "a stored value is not finite");
      }
  }

 private:
  static constexpr std::uint32_t kMissing = std::numeric_limits<std::uint32_t>::max();

  // The first half of a file texel's ABRDF, or nullptr if the sparse file
  // does not store it.
  const std::uint8_t* abrdf(std::uint64_t fileTexel) const {
    std::uint64_t s = fileTexel;
    if (!storage_.empty()) {
      if (storage_[std::size_t(fileTexel)] == kMissing) return nullptr;
      s = storage_[std::size_t(fileTexel)];
    }
    return bytes_.data() + chunkData_[std::size_t(s / perChunk_)] + (s % perChunk_) * abrdfBytes_;
  }

  std::uint64_t abrdfBytes_ = 0, perChunk_ = 1;
  std::vector<std::uint64_t> chunkData_;  // byte offset of each chunk's first ABRDF
  std::vector<std::uint32_t> storage_;    // sparse: file texel -> stored index, or kMissing
};

std::unique_ptr<BtfSource> parse(std::span<const std::uint8_t> bytes, const std::string& name,
                                 const ReadOptions& options, MappedFile file,
                                 std::uint64_t signature) {
  const SignatureInfo* sig = matchSignature(bytes);
  if (sig == nullptr)
    throw InputError(name + ": not a Bonn UBO2014 .btf (no known signature at byte 0)");
  switch (sig->layout) {
    case Layout::Pvf:
      throw InputError(name + ": per-view factorised (PVF) files are not supported (signature " +
                       std::string(sig->text) + ")");
    case Layout::Bdi:
      return std::make_unique<BdiSource>(*sig, bytes, name, options, std::move(file), signature);
    default:
      return std::make_unique<FactorisedSource>(*sig, bytes, name, options, std::move(file),
                                                signature);
  }
}

void addOptions(Fnv1a& h, const ReadOptions& options) {
  h.add(std::uint64_t(options.flipRows));
  h.add(std::uint64_t(options.includeCosine));
}

}  // namespace
}  // namespace lobe::io::ubo2014

namespace lobe::io {

std::unique_ptr<BtfSource> openUbo2014(const std::string& path, const ReadOptions& options) {
  MappedFile file(path);
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(path + ": cannot get the modification time");
  std::error_code ec;
  const std::string absolute = std::filesystem::absolute(path, ec).lexically_normal().string();
  Fnv1a h;
  h.add(std::string_view("ubo2014"));
  h.add(ec ? std::string_view(path) : std::string_view(absolute));
  h.add(std::uint64_t(file.size()));
  h.add(std::uint64_t(st.st_mtim.tv_sec) * 1000000000ull + std::uint64_t(st.st_mtim.tv_nsec));
  ubo2014::addOptions(h, options);
  const std::span<const std::uint8_t> bytes = file.bytes();
  return ubo2014::parse(bytes, path, options, std::move(file), h.value());
}

std::unique_ptr<BtfSource> openUbo2014Bytes(const std::uint8_t* data, std::size_t size,
                                            const std::string& name, const ReadOptions& options) {
  Fnv1a h;
  h.add(std::string_view("ubo2014-bytes"));
  h.add(std::string_view(name));
  h.add(std::uint64_t(size));
  ubo2014::addOptions(h, options);
  return ubo2014::parse({data, size}, name, options, MappedFile(), h.value());
}

bool looksLikeUbo2014(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<std::uint8_t, 10> head{};
  in.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
  return ubo2014::matchSignature({head.data(), std::size_t(in.gcount())}) != nullptr;
}

}  // namespace lobe::io
