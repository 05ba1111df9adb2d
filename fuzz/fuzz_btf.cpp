// libFuzzer target: the UBO2014 `.btf` parser (openUbo2014Bytes) and, for
// inputs that parse, the decoders (readPair, readTexelRows). Every input must
// either parse or throw lobe::InputError; anything else (a crash, a sanitizer
// report, another exception type, an allocation far beyond the input's size)
// is a bug.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "lobe/io/BtfSource.h"
#include "lobe/util/Error.h"

namespace {
// Decoding allocates W H K 3 floats for a full band; above this many values a
// parsed input is only checked by its parse (the work, not the parser, would
// dominate the run).
constexpr std::uint64_t kMaxDecodedValues = std::uint64_t(1) << 18;
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  for (bool flip : {false, true}) {
    lobe::io::ReadOptions options;
    options.flipRows = flip;
    options.includeCosine = !flip;
    try {
      auto src = lobe::io::openUbo2014Bytes(data, size, "fuzz.btf", options);
      const std::uint64_t W = std::uint64_t(src->width()), H = std::uint64_t(src->height());
      const std::uint64_t K = std::uint64_t(src->pairCount());
      if (W * H * K * 3 > kMaxDecodedValues) return 0;
      (void)src->signature();
      std::vector<float> image(W * H * 3);
      for (std::uint64_t k : {std::uint64_t(0), K / 2, K - 1}) src->readPair(int(k), image.data());
      const int rows = std::min(src->height(), 3);
      const int y0 = src->height() - rows;
      std::vector<float> band(std::uint64_t(rows) * W * K * 3);
      src->readTexelRows(y0, rows, band.data());
    } catch (const lobe::InputError&) {
      // The expected outcome for malformed input.
    }
  }
  return 0;
}
