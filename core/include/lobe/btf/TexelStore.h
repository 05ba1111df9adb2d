#pragma once
// The texel-major, half-precision, memory-mapped BTF store (docs/INPUT.md): the ABRDF of one texel
// (all K pairs, RGB) is contiguous, which is the fitter's access pattern. Raw data arrives one
// image per pair; io::buildStore (io/StoreBuild.h) transposes it while streaming.
//
// A store is a `.lbtf` file of version 2 (io/NativeStore.h describes version 1):
//
//   offset  type              field
//   0       char[8]           magic "LOBEBTF1"
//   8       u32               version, 2
//   12      u32               scalar size, 2 (IEEE half)
//   16      u32 x 4           width W, height H, nL, nV
//   32      u64               source signature (BtfSource::signature, 0 if none)
//   40      u32               reductions: 0 = the input, r = 2x2-averaged r times (pyramid)
//   44      u32               hasWeights, 0 or 1
//   48      f64[2 (nL + nV)]  (thetaDeg, phiDeg) of each light, then each view
//   ...     f32[K]            quadrature weights (only if hasWeights)
//   ...     u64               data offset D (a multiple of 4096)
//   D       half[W H K 3]     texel-major values, pair k = v nL + l, then R, G, B
//
// The file ends right after the values. Writers create `path.tmp` and rename
// it into place only when complete, so a crash never leaves a partial store.
// Values above half's range are clamped to +-65504 (and counted).

#include <Imath/half.h>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/btf/Sampling.h"
#include "lobe/util/MappedFile.h"

namespace lobe {

class TexelStore {
 public:
  TexelStore() = default;
  // Maps a version-2 store. Throws InputError("<path>: <problem>") if it is
  // missing, truncated or malformed.
  static TexelStore open(const std::string& path);

  const std::string& path() const { return file_.path(); }
  int width() const { return width_; }
  int height() const { return height_; }
  int texelCount() const { return width_ * height_; }
  const Sampling& sampling() const { return sampling_; }
  int pairCount() const { return sampling_.pairCount(); }
  std::size_t stride() const { return std::size_t(pairCount()) * Btf::kChannels; }
  std::uint64_t sourceSignature() const { return signature_; }
  int reductions() const { return reductions_; }
  std::size_t dataBytes() const { return std::size_t(texelCount()) * stride() * 2; }

  // rho_t as K x 3 halves, pair-major, channel fastest.
  const Imath::half* abrdf(int texel) const { return data_ + std::size_t(texel) * stride(); }
  // rho_t converted to K x 3 floats.
  void abrdf(int texel, float* out) const;
  // Pair k of every texel (W H x 3 floats): a strided gather over the file.
  void readPair(int k, float* rgb) const;
  // All of it, or the window [x0, x0 + w) x [y0, y0 + h), as an in-memory Btf.
  Btf load() const;
  Btf load(int x0, int y0, int w, int h) const;

  // Smallest and largest value, over channels (a full scan).
  std::pair<float, float> valueRange() const;

 private:
  MappedFile file_;
  int width_ = 0, height_ = 0, reductions_ = 0;
  std::uint64_t signature_ = 0;
  Sampling sampling_;
  const Imath::half* data_ = nullptr;
};

struct StoreBuildOptions {
  // Upper bound on the builder's own buffers (decoded images awaiting the
  // transpose, texel bands). Mapped input pages are the kernel's to evict.
  std::size_t memoryBudgetBytes = std::size_t(2) << 30;
  // Called now and then with (done, total) work units; return false to cancel
  // (io::buildStore then removes its temporary file and throws WorkError).
  std::function<bool(std::size_t done, std::size_t total)> progress;
};

// A store file in the making: the header, then the texel-major half values,
// written to `path`.tmp and renamed to `path` by commit(), so that a crash never
// leaves a partial store under the final name.
class StoreWriter {
 public:
  StoreWriter(const std::string& path, int width, int height, const Sampling& sampling,
              std::uint64_t signature, int reductions = 0);
  ~StoreWriter();
  StoreWriter(const StoreWriter&) = delete;
  StoreWriter& operator=(const StoreWriter&) = delete;

  const std::string& path() const;
  // Thread-safe: `count` halves from value `first` on, where value (t K + k) 3 + c
  // is channel c of texel t at pair k.
  void write(std::size_t first, const Imath::half* values, std::size_t count);
  // Syncs and renames the file into place, and maps it.
  TexelStore commit();

 private:
  struct File;
  std::unique_ptr<File> file_;
};

// Where caches live: $LOBE_CACHE_DIR, else $XDG_CACHE_HOME/lobe-studio, else
// ~/.cache/lobe-studio (created on demand).
std::string cacheDirectory();
// The cache file for `key` (a hash of what it is made from): cacheDirectory()/HEX`suffix`.
std::string cachePath(std::uint64_t key, const std::string& suffix);
// Maps the store at `path` into `out` if it exists, is complete and carries
// `signature`; false otherwise (a damaged file is reported and left to be rebuilt).
bool openCurrentStore(const std::string& path, std::uint64_t signature, TexelStore& out);

// The pyramid B_0 .. B_Ih of section 5 (Table 1): level Ih is the input, and
// level i-1 averages 2x2 texels of level i (an odd edge averages what exists)
// down to 1x1. Built streaming, each level a store file next to the input's.
// Note the indexing: levels()[0] is the coarsest, levels().back() the input.
class Pyramid {
 public:
  // Builds (or reuses, by signature) the coarser levels of `finest`.
  static Pyramid build(TexelStore finest, const StoreBuildOptions& options = {});
  int levelCount() const { return int(levels_.size()); }
  const TexelStore& level(int i) const { return levels_[std::size_t(i)]; }
  const TexelStore& finest() const { return levels_.back(); }

 private:
  std::vector<TexelStore> levels_;
};

}  // namespace lobe
