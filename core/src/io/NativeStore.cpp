#include "lobe/io/NativeStore.h"

#include <Imath/half.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <vector>

#include "lobe/util/Error.h"

namespace lobe::io {
namespace {

namespace fs = std::filesystem;

constexpr std::array<char, 8> kMagic = {'L', 'O', 'B', 'E', 'B', 'T', 'F', '1'};
constexpr std::uint32_t kVersion = 1;
// Far above any capture (UBO2014 is 400^2 texels, 151 directions) and small
// enough that W H and nL nV fit an int, as Btf indexes with int.
constexpr std::uint32_t kMaxExtent = 65536;
// Half's largest finite value and smallest normal value (2^-14): outside
// them half overflows or loses precision, so the writer switches to float.
constexpr float kHalfMax = 65504.0f;
constexpr float kHalfMinNormal = 6.103515625e-05f;
// Values converted per I/O call: 1 Mi scalars keeps the buffer at a few MiB.
constexpr std::size_t kChunk = std::size_t(1) << 20;

// ---- Little-endian encoding ----

void putU32(std::vector<unsigned char>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back((unsigned char)(v >> (8 * i)));
}

void putU64(std::vector<unsigned char>& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back((unsigned char)(v >> (8 * i)));
}

void putF32(std::vector<unsigned char>& out, float f) {
  std::uint32_t bits;
  std::memcpy(&bits, &f, 4);
  putU32(out, bits);
}

void putF64(std::vector<unsigned char>& out, double d) {
  std::uint64_t bits;
  std::memcpy(&bits, &d, 8);
  putU64(out, bits);
}

std::uint32_t getU32(const unsigned char* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

std::uint64_t getU64(const unsigned char* p) {
  return std::uint64_t(getU32(p)) | std::uint64_t(getU32(p + 4)) << 32;
}

float getF32(const unsigned char* p) {
  const std::uint32_t bits = getU32(p);
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

double getF64(const unsigned char* p) {
  const std::uint64_t bits = getU64(p);
  double d;
  std::memcpy(&d, &bits, 8);
  return d;
}

float halfBitsToFloat(std::uint16_t bits) {
  Imath::half h;
  h.setBits(bits);
  return float(h);
}

// ---- Reading with positions for messages ----

class Reader {
 public:
  explicit Reader(const std::string& path) : path_(path) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) fail("not a file (or it does not exist)");
    size_ = fs::file_size(path, ec);
    if (ec) fail("cannot get the file size: " + ec.message());
    in_.open(path, std::ios::binary);
    if (!in_) fail("cannot open for reading");
  }

  [[noreturn]] void fail(const std::string& problem) const {
    throw InputError(path_ + ": " + problem);
  }

  std::uint64_t position() const { return pos_; }
  std::uint64_t size() const { return size_; }

  // Fails, naming the field, unless n more bytes are in the file.
  void need(std::uint64_t n, const std::string& what) const {
    if (size_ - pos_ < n)
      fail("truncated at byte " + std::to_string(size_) + " (" + what + " needs " +
           std::to_string(n) + " bytes from byte " + std::to_string(pos_) + ")");
  }

  void read(void* dst, std::size_t n, const std::string& what) {
    need(n, what);
    in_.read(static_cast<char*>(dst), std::streamsize(n));
    if (!in_) fail("read error at byte " + std::to_string(pos_) + " (" + what + ")");
    pos_ += n;
  }

  std::uint32_t u32(const std::string& what) {
    unsigned char b[4];
    read(b, 4, what);
    return getU32(b);
  }

  double f64(const std::string& what) {
    unsigned char b[8];
    read(b, 8, what);
    return getF64(b);
  }

  float f32(const std::string& what) {
    unsigned char b[4];
    read(b, 4, what);
    return getF32(b);
  }

 private:
  std::string path_;
  std::ifstream in_;
  std::uint64_t size_ = 0;
  std::uint64_t pos_ = 0;
};

std::uint32_t readExtent(Reader& r, const std::string& what) {
  const std::uint64_t at = r.position();
  const std::uint32_t v = r.u32(what);
  if (v == 0 || v > kMaxExtent)
    r.fail(what + " " + std::to_string(v) + " at byte " + std::to_string(at) + " is outside 1.." +
           std::to_string(kMaxExtent));
  return v;
}

std::vector<Direction> readDirections(Reader& r, std::uint32_t n, const char* kind) {
  std::vector<Direction> dirs;
  dirs.reserve(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::string what = std::string(kind) + " " + std::to_string(i) + " angles";
    const std::uint64_t at = r.position();
    const double theta = r.f64(what);
    const double phi = r.f64(what);
    // theta is a polar angle; phi may carry any whole number of turns, but a
    // value past +-720 degrees is a corrupt file, not a direction.
    if (!std::isfinite(theta) || !std::isfinite(phi) || theta < 0.0 || theta > 180.0 ||
        std::abs(phi) > 720.0)
      r.fail(what + " at byte " + std::to_string(at) + " are invalid (theta " +
             std::to_string(theta) + ", phi " + std::to_string(phi) +
             "; need theta in 0..180, |phi| <= 720)");
    dirs.push_back(Direction::fromDegrees(theta, phi));
  }
  return dirs;
}

// ---- Writing ----

void checkStorable(const std::string& path, const Btf& btf) {
  auto fail = [&](const std::string& problem) { throw InputError(path + ": " + problem); };
  if (btf.texelCount() <= 0 || btf.pairCount() <= 0) fail("cannot store an empty BTF");
  for (int e : {btf.width(), btf.height(), btf.sampling().lightCount(), btf.sampling().viewCount()})
    if (std::uint32_t(e) > kMaxExtent)
      fail("a size of " + std::to_string(e) + " exceeds the store's limit of " +
           std::to_string(kMaxExtent));
  const auto& w = btf.sampling().weights();
  if (!w.empty() && w.size() != std::size_t(btf.pairCount()))
    fail("the sampling has " + std::to_string(w.size()) + " weights for " +
         std::to_string(btf.pairCount()) + " pairs");
}

// 4 if half would overflow or lose the value to its subnormal range, else 2.
// Also rejects non-finite values, which readNative would refuse.
std::uint32_t chooseScalarSize(const std::string& path, const Btf& btf) {
  std::uint32_t size = 2;
  const std::vector<float>& data = btf.data();
  for (std::size_t i = 0; i < data.size(); ++i) {
    const float a = std::abs(data[i]);
    if (!std::isfinite(a)) {
      const std::size_t t = i / btf.stride(), k = (i % btf.stride()) / Btf::kChannels;
      throw InputError(path + ": cannot store the non-finite value at texel " + std::to_string(t) +
                       ", pair " + std::to_string(k));
    }
    if (a > kHalfMax || (a != 0.0f && a < kHalfMinNormal)) size = 4;
  }
  return size;
}

std::vector<unsigned char> encodeHeader(const Btf& btf, std::uint32_t scalarSize) {
  const Sampling& s = btf.sampling();
  std::vector<unsigned char> out(kMagic.begin(), kMagic.end());
  putU32(out, kVersion);
  putU32(out, scalarSize);
  putU32(out, std::uint32_t(btf.width()));
  putU32(out, std::uint32_t(btf.height()));
  putU32(out, std::uint32_t(s.lightCount()));
  putU32(out, std::uint32_t(s.viewCount()));
  for (const auto* dirs : {&s.lights(), &s.views()})
    for (const Direction& d : *dirs) {
      putF64(out, d.thetaDeg);
      putF64(out, d.phiDeg);
    }
  putU32(out, s.weights().empty() ? 0u : 1u);
  for (float w : s.weights()) putF32(out, w);
  return out;
}

void writeAll(std::ofstream& out, const Btf& btf, std::uint32_t scalarSize) {
  const std::vector<float>& data = btf.data();
  std::vector<unsigned char> buf;
  buf.reserve(kChunk * scalarSize);
  for (std::size_t begin = 0; begin < data.size(); begin += kChunk) {
    const std::size_t end = std::min(data.size(), begin + kChunk);
    buf.clear();
    for (std::size_t i = begin; i < end; ++i) {
      if (scalarSize == 2) {
        const std::uint16_t bits = Imath::half(data[i]).bits();
        buf.push_back((unsigned char)(bits & 0xff));
        buf.push_back((unsigned char)(bits >> 8));
      } else {
        putF32(buf, data[i]);
      }
    }
    out.write(reinterpret_cast<const char*>(buf.data()), std::streamsize(buf.size()));
  }
}

}  // namespace

void writeNative(const std::string& path, const Btf& btf) {
  checkStorable(path, btf);
  const std::uint32_t scalarSize = chooseScalarSize(path, btf);
  const std::vector<unsigned char> header = encodeHeader(btf, scalarSize);

  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw WorkError(path + ": cannot create " + tmp);
    out.write(reinterpret_cast<const char*>(header.data()), std::streamsize(header.size()));
    writeAll(out, btf, scalarSize);
    out.close();
    if (!out) {
      std::error_code ignored;
      fs::remove(tmp, ignored);
      throw WorkError(path + ": writing " + tmp + " failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw WorkError(path + ": cannot rename " + tmp + " into place: " + ec.message());
  }
}

Btf readNative(const std::string& path) {
  Reader r(path);

  std::array<char, 8> magic;
  r.read(magic.data(), magic.size(), "magic");
  if (magic != kMagic) r.fail("not a Lobe Studio BTF store (wrong magic at byte 0)");
  const std::uint32_t version = r.u32("version");
  if (version != kVersion)
    r.fail("unsupported version " + std::to_string(version) + " at byte 8 (this build reads " +
           std::to_string(kVersion) + ")");
  const std::uint32_t scalarSize = r.u32("scalar size");
  if (scalarSize != 2 && scalarSize != 4)
    r.fail("scalar size " + std::to_string(scalarSize) + " at byte 12 is neither 2 nor 4");
  const std::uint32_t width = readExtent(r, "width");
  const std::uint32_t height = readExtent(r, "height");
  const std::uint32_t nL = readExtent(r, "light count");
  const std::uint32_t nV = readExtent(r, "view count");
  const std::uint64_t texels = std::uint64_t(width) * height;
  const std::uint64_t pairs = std::uint64_t(nL) * nV;
  if (texels > std::uint64_t(INT_MAX) || pairs > std::uint64_t(INT_MAX))
    r.fail("sizes " + std::to_string(width) + "x" + std::to_string(height) + " texels, " +
           std::to_string(nL) + "x" + std::to_string(nV) + " pairs are too large");
  // Check the angle block's length before reading it, so a corrupt count
  // reports truncation rather than allocating.
  r.need((std::uint64_t(nL) + nV) * 16, "direction angles");
  std::vector<Direction> lights = readDirections(r, nL, "light");
  std::vector<Direction> views = readDirections(r, nV, "view");
  Sampling sampling(std::move(lights), std::move(views));

  const std::uint64_t flagAt = r.position();
  const std::uint32_t hasWeights = r.u32("weights flag");
  if (hasWeights > 1)
    r.fail("weights flag " + std::to_string(hasWeights) + " at byte " + std::to_string(flagAt) +
           " is neither 0 nor 1");
  if (hasWeights) {
    r.need(pairs * 4, "quadrature weights");
    std::vector<float> weights(pairs);
    for (std::uint64_t k = 0; k < pairs; ++k) {
      const std::uint64_t at = r.position();
      weights[k] = r.f32("quadrature weights");
      if (!std::isfinite(weights[k]) || weights[k] < 0.0f)
        r.fail("weight " + std::to_string(k) + " at byte " + std::to_string(at) +
               " is negative or not finite");
    }
    sampling.setWeights(std::move(weights));
  }

  // texels * pairs < 2^62; bound it so that the byte count cannot wrap.
  if (texels * pairs > std::numeric_limits<std::uint64_t>::max() / (Btf::kChannels * 4))
    r.fail("the texel data would exceed 2^64 bytes");
  const std::uint64_t values = texels * pairs * Btf::kChannels;
  const std::uint64_t dataBytes = values * scalarSize;
  r.need(dataBytes, "texel data");
  if (r.size() - r.position() > dataBytes)
    r.fail(std::to_string(r.size() - r.position() - dataBytes) +
           " unexpected bytes after the texel data (which ends at byte " +
           std::to_string(r.position() + dataBytes) + ")");

  Btf btf(int(width), int(height), std::move(sampling));
  std::vector<float>& data = btf.data();
  std::vector<unsigned char> buf(kChunk * scalarSize);
  for (std::size_t begin = 0; begin < data.size(); begin += kChunk) {
    const std::size_t n = std::min(data.size() - begin, kChunk);
    const std::uint64_t chunkAt = r.position();
    r.read(buf.data(), n * scalarSize, "texel data");
    for (std::size_t i = 0; i < n; ++i) {
      const unsigned char* p = buf.data() + i * scalarSize;
      const float v =
          scalarSize == 2 ? halfBitsToFloat(std::uint16_t(p[0] | p[1] << 8)) : getF32(p);
      if (!std::isfinite(v)) {
        const std::size_t idx = begin + i;
        r.fail("non-finite value at byte " + std::to_string(chunkAt + i * scalarSize) + " (texel " +
               std::to_string(idx / btf.stride()) + ", pair " +
               std::to_string((idx % btf.stride()) / Btf::kChannels) + ")");
      }
      data[begin + i] = v;
    }
  }
  btf.name = path;
  return btf;
}

bool looksLikeNative(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> magic{};
  if (!in.read(magic.data(), magic.size())) return false;
  return magic == kMagic;
}

}  // namespace lobe::io
