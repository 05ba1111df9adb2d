// The native `.lbtf` store: exact round trips in both scalar sizes, and a
// clear InputError, naming the file, for every kind of damage.

#include <Imath/half.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "TempDir.h"
#include "lobe/btf/Btf.h"
#include "lobe/io/NativeStore.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"

namespace {

namespace fs = std::filesystem;
using lobe::Btf;
using lobe::Direction;
using lobe::Sampling;

// A fresh folder per test, removed afterwards.
using NativeStore = lobe::testing::TempDirTest<>;

Sampling smallSampling(bool weights) {
  Sampling s({Direction::fromDegrees(0, 0), Direction::fromDegrees(30, 45),
              Direction::fromDegrees(75, 337.5)},
             {Direction::fromDegrees(15, 0), Direction::fromDegrees(60, 270)});
  if (weights) s.setWeights({0.5f, 1.0f, 1.5f, 2.0f, 0.25f, 3.0f});
  return s;
}

// Values drawn as halves, so that the half store must return them exactly.
Btf halfValuedBtf(int w, int h, bool weights) {
  Btf b(w, h, smallSampling(weights));
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<float> u(-2.0f, 60000.0f);
  for (float& v : b.data()) v = float(Imath::half(u(rng)));
  b.data()[0] = 0.0f;
  b.data()[1] = float(Imath::half(6.103515625e-05f));  // smallest normal half
  b.data()[2] = 65504.0f;
  return b;
}

std::vector<char> readBytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

void writeBytes(const std::string& p, const std::vector<char>& bytes, std::size_t n) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(n));
}

void expectSameSampling(const Sampling& a, const Sampling& b) {
  ASSERT_EQ(a.lightCount(), b.lightCount());
  ASSERT_EQ(a.viewCount(), b.viewCount());
  for (int i = 0; i < a.lightCount(); ++i) {
    EXPECT_EQ(a.lights()[i].thetaDeg, b.lights()[i].thetaDeg);
    EXPECT_EQ(a.lights()[i].phiDeg, b.lights()[i].phiDeg);
    EXPECT_TRUE(a.lights()[i].w.isApprox(b.lights()[i].w));
  }
  for (int i = 0; i < a.viewCount(); ++i) {
    EXPECT_EQ(a.views()[i].thetaDeg, b.views()[i].thetaDeg);
    EXPECT_EQ(a.views()[i].phiDeg, b.views()[i].phiDeg);
  }
  EXPECT_EQ(a.weights(), b.weights());
}

std::uint64_t headerBytes(const Btf& b) {
  const Sampling& s = b.sampling();
  return 32 + 16 * std::uint64_t(s.lightCount() + s.viewCount()) + 4 + 4 * s.weights().size();
}

// Expects readNative(p) to throw an InputError that names p and contains `what`.
void expectInputError(const std::string& p, const std::string& what) {
  try {
    lobe::io::readNative(p);
    ADD_FAILURE() << "no error for " << p << " (expected '" << what << "')";
  } catch (const lobe::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(p), std::string::npos) << m;
    EXPECT_NE(m.find(what), std::string::npos) << m;
  }
}

TEST_F(NativeStore, HalfRoundTripIsBitExact) {
  const Btf b = halfValuedBtf(5, 3, true);
  const std::string p = path("half.lbtf");
  lobe::io::writeNative(p, b);
  EXPECT_FALSE(fs::exists(p + ".tmp"));
  EXPECT_EQ(fs::file_size(p), headerBytes(b) + b.data().size() * 2);  // stored as half

  const Btf r = lobe::io::readNative(p);
  EXPECT_EQ(r.width(), 5);
  EXPECT_EQ(r.height(), 3);
  EXPECT_EQ(r.name, p);
  expectSameSampling(b.sampling(), r.sampling());
  ASSERT_EQ(r.data().size(), b.data().size());
  EXPECT_EQ(std::memcmp(r.data().data(), b.data().data(), b.data().size() * 4), 0);
}

TEST_F(NativeStore, HalfRoundsOtherValuesToNearestHalf) {
  Btf b(2, 2, smallSampling(false));
  for (std::size_t i = 0; i < b.data().size(); ++i) b.data()[i] = 0.1f + 0.37f * float(i);
  const std::string p = path("round.lbtf");
  lobe::io::writeNative(p, b);
  const Btf r = lobe::io::readNative(p);
  for (std::size_t i = 0; i < b.data().size(); ++i)
    EXPECT_NEAR(r.data()[i], b.data()[i], b.data()[i] * 0x1.0p-11) << i;  // half's epsilon / 2
}

TEST_F(NativeStore, FloatIsChosenForValuesOutsideHalfsRange) {
  for (float extreme : {1.0e6f, -7.0e4f, 1.0e-7f}) {
    Btf b = halfValuedBtf(2, 2, false);
    b.data()[3] = extreme;
    const std::string p = path("float.lbtf");
    lobe::io::writeNative(p, b);
    EXPECT_EQ(fs::file_size(p), headerBytes(b) + b.data().size() * 4) << extreme;
    const Btf r = lobe::io::readNative(p);
    EXPECT_EQ(std::memcmp(r.data().data(), b.data().data(), b.data().size() * 4), 0) << extreme;
  }
}

TEST_F(NativeStore, HdrMaterialSurvives) {
  const Sampling s({Direction::fromDegrees(0, 0), Direction::fromDegrees(60, 90)},
                   {Direction::fromDegrees(0, 0), Direction::fromDegrees(45, 180)});
  const Btf b = lobe::synth::generate({"hdr", 16, 16, 2}, s);
  const std::string p = path("hdr.lbtf");
  lobe::io::writeNative(p, b);
  const Btf r = lobe::io::readNative(p);
  EXPECT_EQ(r.data(), b.data());
}

TEST_F(NativeStore, OverwritesAnExistingFile) {
  const std::string p = path("again.lbtf");
  lobe::io::writeNative(p, halfValuedBtf(3, 3, false));
  lobe::io::writeNative(p, halfValuedBtf(2, 1, true));
  EXPECT_EQ(lobe::io::readNative(p).texelCount(), 2);
}

TEST_F(NativeStore, TruncationAtAnyByteNamesTheFile) {
  const Btf b = halfValuedBtf(3, 2, true);
  const std::string good = path("good.lbtf");
  lobe::io::writeNative(good, b);
  const std::vector<char> bytes = readBytes(good);
  const std::size_t header = headerBytes(b);
  ASSERT_EQ(bytes.size(), header + b.data().size() * 2);

  std::vector<std::size_t> cuts;
  for (std::size_t n = 0; n <= header; ++n) cuts.push_back(n);  // every header byte
  for (std::size_t n : {header + 1, header + 2, header + 7, header + 36, bytes.size() / 2,
                        bytes.size() - 2, bytes.size() - 1})
    cuts.push_back(n);
  const std::string p = path("cut.lbtf");
  for (std::size_t n : cuts) {
    SCOPED_TRACE("cut at " + std::to_string(n));
    writeBytes(p, bytes, n);
    expectInputError(p, "truncated at byte " + std::to_string(n));
  }
}

TEST_F(NativeStore, TruncatedDataSaysHowMuchWasNeeded) {
  const Btf b = halfValuedBtf(3, 2, false);
  const std::string good = path("good.lbtf");
  lobe::io::writeNative(good, b);
  const std::vector<char> bytes = readBytes(good);
  const std::string p = path("short.lbtf");
  writeBytes(p, bytes, bytes.size() - 10);
  expectInputError(p, "texel data needs " + std::to_string(b.data().size() * 2) + " bytes");
}

// Copies the good file with four bytes at `offset` replaced by `value`.
void patchU32(const std::vector<char>& good, const std::string& p, std::size_t offset,
              std::uint32_t value) {
  std::vector<char> bytes = good;
  for (int i = 0; i < 4; ++i) bytes[offset + i] = char((value >> (8 * i)) & 0xff);
  writeBytes(p, bytes, bytes.size());
}

TEST_F(NativeStore, RejectsDamagedHeaders) {
  const Btf b = halfValuedBtf(3, 2, true);
  const std::string good = path("good.lbtf");
  lobe::io::writeNative(good, b);
  const std::vector<char> bytes = readBytes(good);
  const std::string p = path("bad.lbtf");

  std::vector<char> magic = bytes;
  magic[3] = 'X';
  writeBytes(p, magic, magic.size());
  expectInputError(p, "magic");
  EXPECT_FALSE(lobe::io::looksLikeNative(p));

  patchU32(bytes, p, 8, 2);
  expectInputError(p, "version 2");
  patchU32(bytes, p, 12, 3);
  expectInputError(p, "scalar size 3");
  patchU32(bytes, p, 16, 0);
  expectInputError(p, "width 0");
  patchU32(bytes, p, 20, 1u << 20);
  expectInputError(p, "height 1048576");
  patchU32(bytes, p, 24, 0xffffffffu);
  expectInputError(p, "light count");
  patchU32(bytes, p, 28, 40000);  // plausible, but the file is far too short for it
  expectInputError(p, "truncated");

  std::vector<char> nan = bytes;
  const double q = std::nan("");
  std::memcpy(nan.data() + 32 + 16, &q, 8);  // light 1's theta
  writeBytes(p, nan, nan.size());
  expectInputError(p, "light 1 angles");

  const std::size_t flagAt = 32 + 16 * 5;
  patchU32(bytes, p, flagAt, 7);
  expectInputError(p, "weights flag 7");

  std::vector<char> trailing = bytes;
  trailing.push_back(0);
  writeBytes(p, trailing, trailing.size());
  expectInputError(p, "1 unexpected bytes");

  std::vector<char> inf = bytes;
  inf[headerBytes(b) + 4] = char(0x00);
  inf[headerBytes(b) + 5] = char(0x7c);  // half +infinity
  writeBytes(p, inf, inf.size());
  expectInputError(p, "non-finite value");

  expectInputError(path("missing.lbtf"), "missing.lbtf");
}

TEST_F(NativeStore, LooksLikeNativeChecksTheMagic) {
  const std::string p = path("good.lbtf");
  lobe::io::writeNative(p, halfValuedBtf(1, 1, false));
  EXPECT_TRUE(lobe::io::looksLikeNative(p));
  EXPECT_FALSE(lobe::io::looksLikeNative(path("missing.lbtf")));
  const std::string other = path("other.bin");
  writeBytes(other, {'!', 'D', 'F', 'M', 'F', '0', '8', 'F', 'C', 'R'}, 10);
  EXPECT_FALSE(lobe::io::looksLikeNative(other));
}

TEST_F(NativeStore, RefusesToStoreNonFiniteValues) {
  Btf b = halfValuedBtf(2, 2, false);
  b.data()[5] = NAN;
  const std::string p = path("nan.lbtf");
  EXPECT_THROW(lobe::io::writeNative(p, b), lobe::InputError);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_FALSE(fs::exists(p + ".tmp"));
}

}  // namespace
