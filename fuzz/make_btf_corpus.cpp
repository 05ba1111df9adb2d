// Writes the seed corpus of fuzz_btf: one small valid file per UBO2014
// signature and variant (2 x 2 directions, 3 x 2 texels), with the test
// writer (lobe/io/Ubo2014Writer.h). Usage: make_btf_corpus DIR
#include <array>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/io/Ubo2014Writer.h"

namespace {

using lobe::Direction;
using lobe::Sampling;
using lobe::io::Ubo2014Factor;
using lobe::io::Ubo2014WriteOptions;

constexpr int kW = 3, kH = 2;

Sampling tinySampling() {
  return Sampling({Direction::fromDegrees(10, 0), Direction::fromDegrees(50, 120)},
                  {Direction::fromDegrees(0, 0), Direction::fromDegrees(40, 300)});
}

// Deterministic small values, distinct per position.
Ubo2014Factor factor(std::size_t rows, int k, float offset) {
  Ubo2014Factor f;
  f.k = k;
  for (std::size_t i = 0; i < rows * std::size_t(k); ++i)
    f.U.push_back(offset + 0.125f * float(i % 7));
  for (std::size_t i = 0; i < std::size_t(kW * kH * k); ++i)
    f.SxV.push_back(0.25f - 0.0625f * float(i % 5));
  return f;
}

std::array<Ubo2014Factor, 3> channels(int k) {
  return {factor(4, k, 0.5f), factor(4, k, 0.0f), factor(4, k, -0.25f)};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_btf_corpus DIR\n");
    return 2;
  }
  const std::string dir = argv[1];
  const Sampling s = tinySampling();

  Ubo2014WriteOptions o;
  lobe::io::writeUbo2014DfmfFactors(dir + "/dfmf-yuv-half.btf", kW, kH, s, channels(2), 1, o);
  o.scalarSize = 4;
  o.metaVersion = 4;
  o.rotationCount = 1;
  lobe::io::writeUbo2014DfmfFactors(dir + "/dfmf-lab-float-v4.btf", kW, kH, s, channels(1), 2, o);
  o.scalarSize = 8;
  o.metaVersion = 1;
  o.rotationCount = 0;
  lobe::io::writeUbo2014DfmfFactors(dir + "/dfmf-ylog-double-v1.btf", kW, kH, s, channels(2), 11,
                                    o);

  Ubo2014WriteOptions f;
  f.layout = Ubo2014WriteOptions::Layout::Fmf12;
  f.dynamicRangeMethod = 1;
  f.heightMap = true;
  lobe::io::writeUbo2014FmfFactors(dir + "/fmf12.btf", kW, kH, s, factor(12, 2, 0.1f), f);
  f.layout = Ubo2014WriteOptions::Layout::Fmf06;
  f.scalarSize = 4;
  lobe::io::writeUbo2014FmfFactors(dir + "/fmf06r.btf", kW, kH, s, factor(12, 2, 0.1f), f);
  f.rotationBlock = false;
  lobe::io::writeUbo2014FmfFactors(dir + "/fmf06.btf", kW, kH, s, factor(12, 1, 0.1f), f);

  lobe::Btf btf(kW, kH, s);
  for (std::size_t i = 0; i < btf.data().size(); ++i) btf.data()[i] = 0.01f * float(i % 97);
  lobe::io::Ubo2014BdiOptions b;
  b.scanLinesPerChunk = 1;
  lobe::io::writeUbo2014Bdi(dir + "/bdi.btf", btf, b);
  b.mask = {1, 0, 1, 1, 1, 0};
  b.cosineFlag = false;
  lobe::io::writeUbo2014Bdi(dir + "/bdi-sparse.btf", btf, b);

  // PVF is refused at the signature; a few bytes keep that path in the corpus.
  std::ofstream(dir + "/pvf.btf", std::ios::binary) << "!PVF06FCR" << std::string(16, '\0');
  return 0;
}
