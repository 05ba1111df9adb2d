#include "Ubo2014Format.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <vector>

namespace lobe::io::ubo2014 {
namespace {

// Tolerance when comparing the light lists of two views: far below the
// dome's 7.5-degree spacing, far above float rounding of the stored radians.
constexpr double kLightTolerance = 1e-5;

// Longest first, so that "!FMF06FCR" wins over its prefix "!FMF06FC".
constexpr SignatureInfo kSignatures[] = {
    {"!DFMF08FCR", Layout::Dfmf, true, "ubo2014-dfmf"},
    {"!FMF12FCER", Layout::Fmf12, true, "ubo2014-fmf12"},
    {"!BDIF06R2!", Layout::Bdi, false, "ubo2014-bdi"},
    {"!FMF06FCR", Layout::Fmf06, true, "ubo2014-fmf06"},
    {"!PVF06FCR", Layout::Pvf, true, "ubo2014-pvf"},
    {"!FMF06FC", Layout::Fmf06, false, "ubo2014-fmf06"},
    {"!PVF06FC", Layout::Pvf, false, "ubo2014-pvf"},
};

// Radians in the file, degrees in Direction. theta is a polar angle; phi may
// carry a turn or two, but past 4 pi it is a corrupt file, not a direction.
Direction readDirection(ByteCursor& c, const std::string& what) {
  const std::uint64_t at = c.position();
  const float theta = c.f32(what);
  const float phi = c.f32(what);
  if (!std::isfinite(theta) || !std::isfinite(phi) || theta < -1e-4f ||
      theta > std::numbers::pi_v<float> + 1e-4f || std::abs(phi) > 4 * std::numbers::pi_v<float>)
    c.fail(what + " (theta " + std::to_string(theta) + ", phi " + std::to_string(phi) +
               " rad) are not a direction",
           at);
  constexpr double toDegrees = 180.0 / std::numbers::pi;
  return Direction::fromDegrees(theta * toDegrees, phi * toDegrees);
}

}  // namespace

const SignatureInfo* matchSignature(std::span<const std::uint8_t> bytes) {
  for (const SignatureInfo& s : kSignatures)
    if (bytes.size() >= s.text.size() &&
        std::memcmp(bytes.data(), s.text.data(), s.text.size()) == 0)
      return &s;
  return nullptr;
}

std::uint64_t scalarBytes(std::uint64_t count, std::uint64_t k, std::uint64_t scalarSize) {
  constexpr std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  if (count == 0 || k == 0) return 0;
  if (count > kMax / k) return kMax;
  const std::uint64_t n = count * k;
  return n > kMax / scalarSize ? kMax : n * scalarSize;
}

Meta readMeta(ByteCursor& c) {
  const std::uint64_t start = c.position();
  const std::uint32_t size = c.u32("meta block size");
  Meta m;
  m.version = c.u32("meta version");
  c.take(3 * 80, "meta strings (setup, sensor, light source)");
  c.f32("pixels per mm");
  c.take(3 * 4, "RGB scale");  // not applied; see the top of Ubo2014Reader.cpp
  if (m.version > 1) m.cosineFlag = c.u32("cosine flag") != 0;
  if (m.version > 2) {
    const std::uint32_t xmlLength = c.u32("XML length");
    c.take(xmlLength, "XML text");
  }
  if (m.version > 3) {
    const std::uint64_t at = c.position();
    m.channels = c.u32("channel count");
    if (m.channels == 0) c.fail("channel count is 0", at);
    c.need(std::uint64_t(m.channels) * 4, "channel names");  // before looping over a huge count
    for (std::uint32_t i = 0; i < m.channels; ++i) {
      const std::uint32_t length = c.u32("channel name length");
      c.take(length, "channel name");
    }
  }
  if (c.position() != start + size)
    c.fail("meta block size " + str(size) + " disagrees with its version-" + str(m.version) +
               " fields, which end at byte " + str(c.position()),
           start);
  if (m.channels != 3)
    c.fail(
        "only 3-channel (RGB) files are supported; this one has " + str(m.channels) + " channels",
        start);
  return m;
}
Sampling readSampling(ByteCursor& c) {
  const std::uint64_t countAt = c.position();
  const std::uint32_t nV = c.u32("view count");
  if (nV == 0) c.fail("view count is 0", countAt);
  c.need(std::uint64_t(nV) * 12, "view directions");  // each view takes at least 12 bytes
  std::vector<Direction> views;
  views.reserve(nV);
  std::vector<Direction> lights;
  for (std::uint32_t v = 0; v < nV; ++v) {
    const std::string view = "view " + str(v);
    views.push_back(readDirection(c, view + " angles"));
    const std::uint64_t at = c.position();
    const std::uint32_t nL = c.u32(view + " light count");
    if (v == 0) {
      if (nL == 0) c.fail("view 0 has no lights", at);
      c.need(std::uint64_t(nL) * 8, view + " light directions");
      lights.reserve(nL);
      for (std::uint32_t l = 0; l < nL; ++l)
        lights.push_back(readDirection(c, view + " light " + str(l) + " angles"));
      continue;
    }
    if (nL != lights.size())
      c.fail(view + " has " + str(nL) + " lights but view 0 has " + str(lights.size()) +
                 " (every view must share one light list)",
             at);
    c.need(std::uint64_t(nL) * 8, view + " light directions");
    constexpr double toRadians = std::numbers::pi / 180.0;
    for (std::uint32_t l = 0; l < nL; ++l) {
      const std::uint64_t lightAt = c.position();
      const float theta = c.f32(view + " light angles");
      const float phi = c.f32(view + " light angles");
      if (!(std::abs(theta - lights[l].thetaDeg * toRadians) <= kLightTolerance) ||
          !(std::abs(phi - lights[l].phiDeg * toRadians) <= kLightTolerance))
        c.fail(view + " light " + str(l) + " (" + std::to_string(theta) + ", " +
                   std::to_string(phi) +
                   " rad) differs from view 0's (every view must share one light list)",
               lightAt);
    }
  }
  if (std::uint64_t(nV) * lights.size() > std::uint64_t(INT_MAX))
    c.fail("sampling of " + str(lights.size()) + " x " + str(nV) + " pairs is too large", countAt);
  return Sampling(std::move(lights), std::move(views));
}

std::uint32_t readExtent(ByteCursor& c, const char* what) {
  const std::uint64_t at = c.position();
  const std::uint32_t v = c.u32(what);
  if (v == 0 || v > std::uint32_t(INT_MAX))
    c.fail(std::string(what) + " " + str(v) + " is invalid", at);
  return v;
}

void skipRotations(ByteCursor& c) {
  const std::uint32_t count = c.u32("rotation count");
  c.take(std::uint64_t(count) * 36, "rotation matrices");
}

void readFactorBody(ByteCursor& c, const std::string& label, Factor& f) {
  const std::uint64_t s = std::uint64_t(f.scalarSize);
  c.take(scalarBytes(std::uint64_t(f.k), 1, s), label + " S");
  const std::uint64_t uBytes = scalarBytes(f.rows, std::uint64_t(f.k), s);
  const std::uint64_t sxvBytes = scalarBytes(f.cols, std::uint64_t(f.k), s);
  c.need(uBytes, label + " U");
  c.need(sxvBytes, label + " SxV");
  c.need(uBytes + sxvBytes, label + " U and SxV");
  const std::uint64_t uAt = c.position();
  const std::uint8_t* u = c.take(uBytes, label + " U");
  f.sxvAt = c.position();
  f.sxv = c.take(sxvBytes, label + " SxV");

  f.U.resize(Eigen::Index(f.rows), f.k);
  float* dst = f.U.data();
  const std::size_t n = std::size_t(f.rows) * std::size_t(f.k);
  bool finite = true;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = u + i * s;
    float v;
    if (s == 2) {
      v = halfToFloat(ByteCursor::load16(p));
    } else if (s == 4) {
      std::memcpy(&v, p, 4);
    } else {
      double d;
      std::memcpy(&d, p, 8);
      v = float(d);
    }
    finite &= std::isfinite(v);
    dst[i] = v;
  }
  if (!finite) {
    const std::size_t bad =
        std::size_t(std::find_if(dst, dst + n, [](float v) { return !std::isfinite(v); }) - dst);
    c.fail(label + " U holds a non-finite value (row " + str(bad / std::size_t(f.k)) + ")",
           uAt + bad * s);
  }
}

void readFactorSizes(ByteCursor& c, const std::string& label, Factor& f, std::uint64_t rows,
                     const std::string& rowsMeaning, std::uint64_t cols) {
  const std::uint64_t at = c.position();
  const std::uint32_t k = c.u32(label + " component count");
  if (k == 0) c.fail(label + " has 0 components", at);
  f.k = Eigen::Index(k);
  const std::uint64_t rowsAt = c.position();
  f.rows = c.u32(label + " row count");
  if (f.rows != rows)
    c.fail(label + " has " + str(f.rows) + " rows; expected " + rowsMeaning + " = " + str(rows),
           rowsAt);
  const std::uint64_t colsAt = c.position();
  f.cols = c.u32(label + " column count");
  if (f.cols != cols)
    c.fail(label + " has " + str(f.cols) + " columns; expected W H = " + str(cols), colsAt);
}

int readScalarSize(ByteCursor& c, const std::string& label) {
  const std::uint64_t at = c.position();
  const int s = c.u8(label + " scalar size");
  if (s != 2 && s != 4 && s != 8)
    c.fail(label + " scalar size " + std::to_string(s) + " is not 2, 4 or 8", at);
  return s;
}

// DFMF (three factors, one per decorrelated channel) and FMF (one factor
// whose rows interleave the channels).
}  // namespace lobe::io::ubo2014
