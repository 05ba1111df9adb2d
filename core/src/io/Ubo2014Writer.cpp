#include "lobe/io/Ubo2014Writer.h"

#include <Imath/half.h>

#include <Eigen/Dense>
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <string_view>

#include "lobe/btf/Btf.h"
#include "lobe/util/Error.h"

namespace lobe::io {
namespace {

namespace fs = std::filesystem;
using Eigen::Index;
using Eigen::MatrixXd;

// Half's largest finite value.
constexpr float kHalfMax = 65504.0f;
// Extra columns of the randomized range finder beyond the rank kept, and its
// power iterations: Halko, Martinsson & Tropp 2011 (sec. 4.2 and 4.5) find
// 5-10 extra columns and 1-2 iterations enough for slowly decaying spectra.
constexpr Index kOversampling = 10;
constexpr int kPowerIterations = 2;
// Texels per block when the YUV matrices are formed on the fly.
constexpr Index kTexelBlock = 64;
// SxV rows per streamed block.
constexpr std::size_t kSxvBlock = 4096;

// The reader's YUV -> RGB matrix (docs/FORMATS.md 7).
Eigen::Matrix3d yuvToRgb() {
  Eigen::Matrix3d m;
  m << 1, 0, 1.13983, 1, -0.39465, -0.5806, 1, 2.03211, 0;
  return m;
}

// Buffered little-endian output into `path.tmp`, renamed into place by
// commit(); destroyed uncommitted (an exception), it removes the tmp file.
class FileWriter {
 public:
  explicit FileWriter(const std::string& path) : path_(path), tmp_(path + ".tmp") {
    out_.open(tmp_, std::ios::binary | std::ios::trunc);
    if (!out_) throw WorkError(path_ + ": cannot create " + tmp_);
  }
  ~FileWriter() {
    if (!committed_) {
      out_.close();
      std::error_code ignored;
      fs::remove(tmp_, ignored);
    }
  }
  FileWriter(const FileWriter&) = delete;
  FileWriter& operator=(const FileWriter&) = delete;

  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(path_ + ": " + problem);
  }

  void raw(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    buf_.insert(buf_.end(), b, b + n);
    if (buf_.size() >= (std::size_t(1) << 20)) flush();
  }
  void u8(std::uint8_t v) { raw(&v, 1); }
  void u16(std::uint16_t v) {
    const std::uint8_t b[2] = {std::uint8_t(v), std::uint8_t(v >> 8)};
    raw(b, 2);
  }
  void u32(std::uint32_t v) {
    const std::uint8_t b[4] = {std::uint8_t(v), std::uint8_t(v >> 8), std::uint8_t(v >> 16),
                               std::uint8_t(v >> 24)};
    raw(b, 4);
  }
  void i32(std::int32_t v) { u32(std::uint32_t(v)); }
  void f32(float f) {
    std::uint32_t b;
    std::memcpy(&b, &f, 4);
    u32(b);
  }
  void f64(double d) {
    std::uint64_t b;
    std::memcpy(&b, &d, 8);
    u32(std::uint32_t(b));
    u32(std::uint32_t(b >> 32));
  }
  void text(std::string_view s, std::size_t width) {  // fixed width, zero padded
    std::vector<char> field(width, '\0');
    std::memcpy(field.data(), s.data(), std::min(width - 1, s.size()));
    raw(field.data(), width);
  }
  // A factor or value at the file's scalar size; refuses what it cannot hold.
  void scalar(float v, int scalarSize, const char* what) {
    if (!std::isfinite(v)) fail(std::string("cannot store the non-finite ") + what + " value");
    if (scalarSize == 2) {
      if (std::abs(v) > kHalfMax)
        fail(std::string("the ") + what + " value " + std::to_string(v) +
             " exceeds half's range (use scalar size 4)");
      u16(Imath::half(v).bits());
    } else if (scalarSize == 4) {
      f32(v);
    } else {
      f64(double(v));
    }
  }

  void commit() {
    flush();
    out_.close();
    if (!out_) throw WorkError(path_ + ": writing " + tmp_ + " failed (disk full?)");
    std::error_code ec;
    fs::rename(tmp_, path_, ec);
    if (ec) throw WorkError(path_ + ": cannot rename " + tmp_ + " into place: " + ec.message());
    committed_ = true;
  }

 private:
  void flush() {
    out_.write(reinterpret_cast<const char*>(buf_.data()), std::streamsize(buf_.size()));
    buf_.clear();
  }

  std::string path_, tmp_;
  std::ofstream out_;
  std::vector<std::uint8_t> buf_;
  bool committed_ = false;
};

void checkLayout(const std::string& path, int width, int height, const Sampling& s, int scalarSize,
                 int metaVersion) {
  auto fail = [&](const std::string& problem) { throw InputError(path + ": " + problem); };
  if (width <= 0 || height <= 0 || std::int64_t(width) * height > INT_MAX)
    fail("invalid texture size " + std::to_string(width) + " x " + std::to_string(height));
  if (s.lightCount() == 0 || s.viewCount() == 0) fail("the sampling is empty");
  if (scalarSize != 2 && scalarSize != 4 && scalarSize != 8)
    fail("scalar size " + std::to_string(scalarSize) + " is not 2, 4 or 8");
  if (metaVersion < 1 || metaVersion > 4)
    fail("meta version " + std::to_string(metaVersion) + " is not 1..4");
}

// Signature, meta block, sampling and texture size (docs/FORMATS.md 1-4).
void writeCommonHeader(FileWriter& w, std::string_view signature, int metaVersion, bool cosineFlag,
                       const Sampling& s, int width, int height,
                       const char* const channelNames[3]) {
  static constexpr std::string_view kXml = "<btf writer=\"Lobe Studio\"/>";
  w.raw(signature.data(), signature.size());
  std::uint32_t size = 4 + 4 + 3 * 80 + 4 + 3 * 4;
  if (metaVersion > 1) size += 4;
  if (metaVersion > 2) size += 4 + std::uint32_t(kXml.size());
  if (metaVersion > 3) {
    size += 4;
    for (int c = 0; c < 3; ++c) size += 4 + std::uint32_t(std::strlen(channelNames[c]));
  }
  w.u32(size);
  w.u32(std::uint32_t(metaVersion));
  w.text("Lobe Studio (synthetic)", 80);
  w.text("none", 80);
  w.text("none", 80);
  w.f32(1.0f);                              // pixels per mm
  for (int c = 0; c < 3; ++c) w.f32(1.0f);  // RGB scale
  if (metaVersion > 1) w.u32(cosineFlag ? 1 : 0);
  if (metaVersion > 2) {
    w.u32(std::uint32_t(kXml.size()));
    w.raw(kXml.data(), kXml.size());
  }
  if (metaVersion > 3) {
    w.u32(3);
    for (int c = 0; c < 3; ++c) {
      w.u32(std::uint32_t(std::strlen(channelNames[c])));
      w.raw(channelNames[c], std::strlen(channelNames[c]));
    }
  }
  constexpr double toRadians = std::numbers::pi / 180.0;
  w.u32(std::uint32_t(s.viewCount()));
  for (const Direction& v : s.views()) {
    w.f32(float(v.thetaDeg * toRadians));
    w.f32(float(v.phiDeg * toRadians));
    w.u32(std::uint32_t(s.lightCount()));
    for (const Direction& l : s.lights()) {
      w.f32(float(l.thetaDeg * toRadians));
      w.f32(float(l.phiDeg * toRadians));
    }
  }
  w.u32(std::uint32_t(width));
  w.u32(std::uint32_t(height));
}

void writeRotations(FileWriter& w, std::uint32_t count) {
  w.u32(count);
  for (std::uint32_t i = 0; i < count; ++i)
    for (int j = 0; j < 9; ++j) w.f32(j % 4 == 0 ? 1.0f : 0.0f);  // identity
}

void checkFactor(const FileWriter& w, const Ubo2014Factor& f, std::size_t rows, std::size_t cols,
                 const std::string& label) {
  if (f.k < 1) w.fail(label + " has " + std::to_string(f.k) + " components; at least 1 is needed");
  const std::size_t k = std::size_t(f.k);
  if (f.U.size() != rows * k)
    w.fail(label + " U holds " + std::to_string(f.U.size()) + " values; " + std::to_string(rows) +
           " x " + std::to_string(k) + " are needed");
  if (!f.sxvRows && f.SxV.size() != cols * k)
    w.fail(label + " SxV holds " + std::to_string(f.SxV.size()) + " values; " +
           std::to_string(cols) + " x " + std::to_string(k) + " are needed");
  if (!f.S.empty() && f.S.size() != k)
    w.fail(label + " S holds " + std::to_string(f.S.size()) + " values for " + std::to_string(k) +
           " components");
  if (rows > UINT32_MAX || cols > UINT32_MAX)
    w.fail(label + " is too large for the format's u32 sizes");
}

// S, U and SxV (streamed in blocks when sxvRows is given).
void writeFactorBody(FileWriter& w, const Ubo2014Factor& f, std::size_t cols, int scalarSize) {
  const std::size_t k = std::size_t(f.k);
  for (std::size_t j = 0; j < k; ++j) w.scalar(f.S.empty() ? 0.0f : f.S[j], scalarSize, "S");
  for (float v : f.U) w.scalar(v, scalarSize, "U");
  if (!f.sxvRows) {
    for (float v : f.SxV) w.scalar(v, scalarSize, "SxV");
    return;
  }
  std::vector<float> block(kSxvBlock * k);
  for (std::size_t row0 = 0; row0 < cols; row0 += kSxvBlock) {
    const std::size_t n = std::min(kSxvBlock, cols - row0);
    f.sxvRows(row0, n, block.data());
    for (std::size_t i = 0; i < n * k; ++i) w.scalar(block[i], scalarSize, "SxV");
  }
}

// ---- Randomized truncated SVD (Halko, Martinsson & Tropp 2011, Alg. 4.4 + 5.1) ----

// An orthonormal basis of the columns of m (same shape).
MatrixXd orthonormalBasis(const MatrixXd& m) {
  Eigen::HouseholderQR<MatrixXd> qr(m);
  return qr.householderQ() * MatrixXd::Identity(m.rows(), m.cols());
}

// Calls f(t0, n, a) for blocks of texels, a[c] the K x n matrix of YUV
// channel c, so the K x W H matrices are never held whole.
template <class F>
void forEachYuvBlock(const Btf& btf, const Eigen::Matrix3d& toYuv, F&& f) {
  const Index K = btf.pairCount(), N = btf.texelCount();
  std::array<MatrixXd, 3> a;
  for (auto& m : a) m.resize(K, kTexelBlock);
  for (Index t0 = 0; t0 < N; t0 += kTexelBlock) {
    const Index n = std::min(kTexelBlock, N - t0);
    for (Index i = 0; i < n; ++i) {
      const float* rho = btf.abrdf(int(t0 + i));
      for (Index k = 0; k < K; ++k) {
        const Eigen::Vector3d rgb(rho[3 * k], rho[3 * k + 1], rho[3 * k + 2]);
        const Eigen::Vector3d yuv = toYuv * rgb;
        for (int c = 0; c < 3; ++c) a[std::size_t(c)](k, i) = yuv[c];
      }
    }
    f(t0, n, a);
  }
}

}  // namespace

float roundToScalar(float v, int scalarSize) {
  return scalarSize == 2 ? float(Imath::half(v)) : v;
}

std::array<float, 3> Ubo2014Dfmf::rgb(int texel, int pair) const {
  std::array<float, 3> yuv{};
  for (int c = 0; c < 3; ++c) {
    const Ubo2014Factor& f = channels[std::size_t(c)];
    const std::size_t k = std::size_t(f.k);
    const float* u = f.U.data() + std::size_t(pair) * k;
    const float* v = f.SxV.data() + std::size_t(texel) * k;
    float sum = 0.0f;
    for (std::size_t j = 0; j < k; ++j) sum += u[j] * v[j];
    yuv[std::size_t(c)] = sum;
  }
  return {yuv[0] + 1.13983f * yuv[2], yuv[0] - 0.39465f * yuv[1] - 0.5806f * yuv[2],
          yuv[0] + 2.03211f * yuv[1]};
}

Ubo2014Dfmf factoriseUbo2014Dfmf(const Btf& btf, int components) {
  const Index K = btf.pairCount(), N = btf.texelCount();
  if (K == 0 || N == 0) throw InputError(btf.name + ": cannot factorise an empty BTF");
  if (components < 1)
    throw InputError(btf.name + ": " + std::to_string(components) +
                     " components; at least 1 is needed");
  const Index r = std::min<Index>(components, std::min(K, N));
  const Index p = std::min(r + kOversampling, std::min(K, N));
  const Eigen::Matrix3d toYuv = yuvToRgb().inverse();

  // Y = A Omega for a Gaussian Omega (fixed seed: files are reproducible).
  std::mt19937_64 rng(2014);
  std::normal_distribution<double> gauss;
  MatrixXd omega(N, p);
  for (Index j = 0; j < p; ++j)
    for (Index t = 0; t < N; ++t) omega(t, j) = gauss(rng);
  std::array<MatrixXd, 3> y, q, z;
  for (auto& m : y) m = MatrixXd::Zero(K, p);
  for (auto& m : z) m.resize(N, p);
  auto multiplyA = [&](const std::array<MatrixXd, 3>& right) {  // y = A right (N x p)
    for (auto& m : y) m.setZero();
    forEachYuvBlock(btf, toYuv, [&](Index t0, Index n, const std::array<MatrixXd, 3>& a) {
      for (std::size_t c = 0; c < 3; ++c)
        y[c].noalias() += a[c].leftCols(n) * right[c].middleRows(t0, n);
    });
  };
  auto multiplyAt = [&](const std::array<MatrixXd, 3>& left) {  // z = A^T left (K x p)
    forEachYuvBlock(btf, toYuv, [&](Index t0, Index n, const std::array<MatrixXd, 3>& a) {
      for (std::size_t c = 0; c < 3; ++c)
        z[c].middleRows(t0, n).noalias() = a[c].leftCols(n).transpose() * left[c];
    });
  };
  multiplyA({omega, omega, omega});
  // Power iterations, re-orthonormalised each half step for stability (Alg. 4.4).
  for (int it = 0; it < kPowerIterations; ++it) {
    for (std::size_t c = 0; c < 3; ++c) q[c] = orthonormalBasis(y[c]);
    multiplyAt(q);
    std::array<MatrixXd, 3> zq;
    for (std::size_t c = 0; c < 3; ++c) zq[c] = orthonormalBasis(z[c]);
    multiplyA(zq);
  }
  for (std::size_t c = 0; c < 3; ++c) q[c] = orthonormalBasis(y[c]);
  multiplyAt(q);  // z = B^T = A^T Q

  Ubo2014Dfmf out;
  out.width = btf.width();
  out.height = btf.height();
  out.sampling = btf.sampling();
  double largest = 0.0;
  for (std::size_t c = 0; c < 3; ++c) {
    // B^T = Ub Sigma Vb^T, so A ~= Q B = (Q Vb) Sigma Ub^T: U = Q Vb, SxV = Ub Sigma.
    Eigen::BDCSVD<MatrixXd> svd(z[c], Eigen::ComputeThinU | Eigen::ComputeThinV);
    const MatrixXd u = q[c] * svd.matrixV().leftCols(r);
    const MatrixXd sxv = svd.matrixU().leftCols(r) * svd.singularValues().head(r).asDiagonal();
    Ubo2014Factor& f = out.channels[c];
    f.k = int(r);
    f.S.resize(std::size_t(r));
    f.U.resize(std::size_t(K * r));
    f.SxV.resize(std::size_t(N * r));
    for (Index j = 0; j < r; ++j) f.S[std::size_t(j)] = float(svd.singularValues()[j]);
    for (Index k = 0; k < K; ++k)
      for (Index j = 0; j < r; ++j) f.U[std::size_t(k * r + j)] = float(u(k, j));
    for (Index t = 0; t < N; ++t)
      for (Index j = 0; j < r; ++j) f.SxV[std::size_t(t * r + j)] = float(sxv(t, j));
    largest = std::max({largest, u.cwiseAbs().maxCoeff(), sxv.cwiseAbs().maxCoeff(),
                        svd.singularValues().head(r).maxCoeff()});
  }
  out.scalarSize = largest <= kHalfMax ? 2 : 4;
  for (Ubo2014Factor& f : out.channels)
    for (auto* values : {&f.S, &f.U, &f.SxV})
      for (float& v : *values) v = roundToScalar(v, out.scalarSize);
  return out;
}

Ubo2014Dfmf writeUbo2014Dfmf(const std::string& path, const Btf& btf, int components) {
  Ubo2014Dfmf stored = factoriseUbo2014Dfmf(btf, components);
  Ubo2014WriteOptions options;
  options.scalarSize = stored.scalarSize;
  options.metaVersion = 3;
  options.cosineFlag = true;  // Btf values include cos theta_l (BtfSource.h)
  writeUbo2014DfmfFactors(path, stored.width, stored.height, stored.sampling, stored.channels, 1,
                          options);
  return stored;
}

void writeUbo2014DfmfFactors(const std::string& path, int width, int height,
                             const Sampling& sampling, const std::array<Ubo2014Factor, 3>& channels,
                             int colourModel, const Ubo2014WriteOptions& options) {
  checkLayout(path, width, height, sampling, options.scalarSize, options.metaVersion);
  FileWriter w(path);
  const std::size_t rows = std::size_t(sampling.pairCount());
  const std::size_t cols = std::size_t(width) * std::size_t(height);
  for (int c = 0; c < 3; ++c)
    checkFactor(w, channels[std::size_t(c)], rows, cols, "channel " + std::to_string(c));
  static const char* const kNames[3] = {"Y", "U", "V"};
  writeCommonHeader(w, "!DFMF08FCR", options.metaVersion, options.cosineFlag, sampling, width,
                    height, kNames);
  writeRotations(w, options.rotationCount);
  int maxK = 0;
  for (const Ubo2014Factor& f : channels) maxK = std::max(maxK, f.k);
  w.u32(std::uint32_t(maxK));
  w.i32(colourModel);
  for (float m : options.colourMean) w.f32(m);
  for (float m : options.colourMatrix) w.f32(m);
  for (const Ubo2014Factor& f : channels) {
    w.u8(std::uint8_t(options.scalarSize));
    w.u32(std::uint32_t(f.k));
    w.u32(std::uint32_t(rows));
    w.u32(std::uint32_t(cols));
    writeFactorBody(w, f, cols, options.scalarSize);
  }
  w.commit();
}

void writeUbo2014FmfFactors(const std::string& path, int width, int height,
                            const Sampling& sampling, const Ubo2014Factor& factor,
                            const Ubo2014WriteOptions& options) {
  checkLayout(path, width, height, sampling, options.scalarSize, options.metaVersion);
  if (options.layout == Ubo2014WriteOptions::Layout::Dfmf)
    throw InputError(path + ": writeUbo2014FmfFactors needs layout Fmf12 or Fmf06");
  FileWriter w(path);
  const std::size_t rows = 3 * std::size_t(sampling.pairCount());
  const std::size_t cols = std::size_t(width) * std::size_t(height);
  checkFactor(w, factor, rows, cols, "FMF");
  const bool fmf12 = options.layout == Ubo2014WriteOptions::Layout::Fmf12;
  const bool rotations = fmf12 || options.rotationBlock;
  static const char* const kNames[3] = {"R", "G", "B"};
  writeCommonHeader(w, fmf12 ? "!FMF12FCER" : (rotations ? "!FMF06FCR" : "!FMF06FC"),
                    options.metaVersion, options.cosineFlag, sampling, width, height, kNames);
  if (rotations) writeRotations(w, options.rotationCount);
  if (fmf12) {
    w.u8(2);  // header version: dynamic range method and height map follow
    w.u32(options.dynamicRangeMethod);
    w.u32(options.heightMap ? std::uint32_t(width) : 0);
    w.u32(options.heightMap ? std::uint32_t(height) : 0);
    if (options.heightMap)
      for (std::size_t i = 0; i < cols; ++i) w.u16(0);
  }
  w.u32(std::uint32_t(factor.k));
  w.u8(std::uint8_t(options.scalarSize));
  w.u32(std::uint32_t(factor.k));
  w.u32(std::uint32_t(rows));
  w.u32(std::uint32_t(cols));
  writeFactorBody(w, factor, cols, options.scalarSize);
  w.commit();
}

void writeUbo2014Bdi(const std::string& path, const Btf& btf, const Ubo2014BdiOptions& options) {
  checkLayout(path, btf.width(), btf.height(), btf.sampling(), 2, options.metaVersion);
  const std::size_t T = std::size_t(btf.texelCount());
  if (options.scanLinesPerChunk < 1)
    throw InputError(path + ": " + std::to_string(options.scanLinesPerChunk) +
                     " scan lines per chunk; at least 1 is needed");
  const bool sparse = !options.mask.empty();
  if (sparse && options.mask.size() != T)
    throw InputError(path + ": the mask holds " + std::to_string(options.mask.size()) +
                     " bytes for " + std::to_string(T) + " texels");
  std::vector<int> stored;  // file texels in storage order
  for (std::size_t t = 0; t < T; ++t)
    if (!sparse || options.mask[t] != 0) stored.push_back(int(t));
  const std::size_t abrdfBytes = btf.stride() * 2;
  const std::size_t perChunk = std::size_t(btf.width()) * std::size_t(options.scanLinesPerChunk);
  if (perChunk * abrdfBytes > UINT32_MAX)
    throw InputError(path + ": a chunk of " + std::to_string(perChunk) +
                     " ABRDFs exceeds the format's u32 chunk size; use fewer scan lines per chunk");

  FileWriter w(path);
  static const char* const kNames[3] = {"R", "G", "B"};
  writeCommonHeader(w, "!BDIF06R2!", options.metaVersion, options.cosineFlag, btf.sampling(),
                    btf.width(), btf.height(), kNames);
  w.u32(std::uint32_t(options.scanLinesPerChunk));
  w.u8(sparse ? 2 : 0);
  for (std::size_t t = 0; t < T; ++t) w.u8(sparse ? (options.mask[t] != 0 ? 1 : 0) : 1);
  writeRotations(w, 0);
  for (std::size_t s0 = 0; s0 < stored.size(); s0 += perChunk) {
    const std::size_t n = std::min(perChunk, stored.size() - s0);
    w.u32(std::uint32_t(n * abrdfBytes));
    for (std::size_t i = s0; i < s0 + n; ++i) {
      const float* rho = btf.abrdf(stored[i]);
      for (std::size_t j = 0; j < btf.stride(); ++j) w.scalar(rho[j], 2, "BTF");
    }
  }
  w.commit();
}

}  // namespace lobe::io
