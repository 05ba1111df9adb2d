#pragma once
// The measured BTF on the GPU for raw-data rendering, the baseline of section 6.3:
// one texture-array layer per measured pair k = v nL + l (RGBA16F, mipmapped by the
// driver's 2x2 box filter, like the pyramid of section 5), and the nearest-pair
// interpolation of NearestDirections: 3 lights x 3 views = 9 filtered fetches per
// light.
//
// Drivers cap an array's layers (GL_MAX_ARRAY_TEXTURE_LAYERS: 2048 on llvmpipe and
// NVIDIA), below UBO2003's 6561 pairs, so the pairs are split into pages of at most
// that many layers: pair k is layer k % pageLayers of page k / pageLayers.

#include <functional>
#include <memory>
#include <vector>

#include "GlObjects.h"
#include "GlProgram.h"
#include "ParameterTextures.h"
#include "lobe/btf/Sampling.h"
#include "lobe/gpu/MaterialRenderer.h"
#include "lobe/gpu/NearestDirections.h"

namespace lobe::io {
class BtfSource;
}

namespace lobe::gpu {

class GlContext;

class RawBtfTextures {
 public:
  // Reads every pair of `source` (BtfSource::readPair) and uploads it. Throws
  // GpuError if the driver cannot hold it, InputError for unreadable data.
  // `maxPageLayers` (0: the driver's limit) lets tests exercise several pages.
  RawBtfTextures(GlContext& context, const io::BtfSource& source, int maxPageLayers = 0);
  // The same from data read beforehand (on another thread, MeasuredData::read).
  RawBtfTextures(GlContext& context, const MeasuredData& data, int maxPageLayers = 0);

  int width() const { return width_; }
  int height() const { return height_; }
  const Sampling& sampling() const { return sampling_; }
  int pages() const { return int(pages_.size()); }
  int pageLayers() const { return pageLayers_; }
  const NearestDirections& lights() const { return *lights_; }
  const NearestDirections& views() const { return *views_; }

  // The shader's compile-time shape (LOBE_RAW_*).
  Defines defines() const;
  // Binds the pages, the candidate grids and the direction block.
  void bind(TextureFilter filter, bool repeat) const;

 private:
  // Pair k as width x height RGB floats.
  using PairReader = std::function<void(int k, float* rgb)>;
  RawBtfTextures(GlContext& context, int width, int height, const Sampling& sampling,
                 const PairReader& readPair, int maxPageLayers);

  int width_ = 0, height_ = 0, pageLayers_ = 0;
  Sampling sampling_;
  std::unique_ptr<NearestDirections> lights_, views_;
  std::vector<GlTexture> pages_;
  GlTexture lightCandidates_, viewCandidates_;
  GlBuffer directions_;
};

}  // namespace lobe::gpu
