// BtfSource::readTexelRows's default, for the fuzz build only: the real one
// lives in core/src/io/BtfSource.cpp next to openSource, whose dependencies
// (stores, image decoders, TBB) the parsers under test do not need. The UBO2014
// sources override it; this definition only provides BtfSource's vtable.
#include <cstddef>
#include <vector>

#include "lobe/io/BtfSource.h"

namespace lobe::io {

void BtfSource::readTexelRows(int y0, int rows, float* out) const {
  const std::size_t K = std::size_t(pairCount()), W = std::size_t(width_);
  std::vector<float> image(std::size_t(texelCount()) * 3);
  for (std::size_t k = 0; k < K; ++k) {
    readPair(int(k), image.data());
    for (std::size_t t = 0; t < std::size_t(rows) * W; ++t)
      for (std::size_t c = 0; c < 3; ++c)
        out[(t * K + k) * 3 + c] = image[(std::size_t(y0) * W + t) * 3 + c];
  }
}

}  // namespace lobe::io
