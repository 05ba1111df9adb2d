#pragma once
// A raw BTF on disk, read in its own order (docs/INPUT.md): image
// folders deliver one image per (light, view) pair, factorised or chunked
// `.btf` files deliver bands of texel rows cheaply. The texel-major store
// (btf/TexelStore.h) is built from either access and is what the fitter reads.
//
// Conventions shared by every source:
//   - values are linear RGB radiance ratios as measured, HDR, never clamped;
//   - the foreshortening cosine is included, as in photographs of a sample
//     (docs/MODEL.md, section 6.3: "Measured BTFs already hold the cosine"). A
//     UBO2014 file whose cosine flag is clear is multiplied by cos theta_l;
//   - texel t = y W + x, y = 0 the top image row (see ReadOptions::flipRows);
//   - pair k = v nL + l, light fastest (btf/Sampling.h).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "lobe/btf/Sampling.h"

namespace lobe {
class Btf;
}

namespace lobe::io {

struct ReadOptions {
  // UBO2014 readers disagree on the row order of SxV (docs/FORMATS.md 6). false:
  // row y of the file is image row y, top first (our documented default).
  bool flipRows = false;
  // UBO2014: multiply by cos theta_l when the file's cosine flag is clear, so
  // every source holds the cosine (see above). false leaves values as stored.
  bool includeCosine = true;
};

class BtfSource {
 public:
  virtual ~BtfSource() = default;

  // "ubo2003", "utia", "atrium", "ubo2014-dfmf", "ubo2014-fmf12",
  // "ubo2014-fmf06", "ubo2014-bdi", "native", "generated".
  const std::string& format() const { return format_; }
  const std::string& path() const { return path_; }
  int width() const { return width_; }
  int height() const { return height_; }
  int texelCount() const { return width_ * height_; }
  const Sampling& sampling() const { return sampling_; }
  int pairCount() const { return sampling_.pairCount(); }
  // Problems the reader recovered from (for example ignored files), one line each.
  const std::vector<std::string>& warnings() const { return warnings_; }

  // true: readPair is the cheap access (image folders); false: readTexelRows is.
  virtual bool pairMajor() const = 0;

  // Linear RGB of pair k: W H x 3 floats, texel-major (t = y W + x), RGB
  // interleaved. Safe to call from several threads at once. Throws
  // lobe::InputError naming the file for bad data found while decoding.
  virtual void readPair(int k, float* rgb) const = 0;

  // Texel rows [y0, y0 + rows): rows W texels, each K x 3 floats (pair-major,
  // RGB interleaved), the layout of Btf::abrdf. Safe to call concurrently.
  // The default reads every pair (slow; for pair-major sources).
  virtual void readTexelRows(int y0, int rows, float* out) const;

  // A hash of what the data depends on: the paths, sizes and modification
  // times of the input files and the read options. The texel-major cache is
  // reused only while this is unchanged.
  virtual std::uint64_t signature() const = 0;

  // True for a native version-2 store, which is already texel-major and mappable.
  virtual bool isMappedStore() const { return false; }

 protected:
  std::string format_;
  std::string path_;
  int width_ = 0;
  int height_ = 0;
  Sampling sampling_;
  std::vector<std::string> warnings_;
};

// Detects the layout from the path: a folder of UBO2003 / UTIA / ATRIUM images
// (from the file names), a UBO2014 `.btf` (from its signature) or a native
// store (from its magic). Throws lobe::InputError("<path>: <problem>").
std::unique_ptr<BtfSource> openSource(const std::string& path, const ReadOptions& options = {});

// An in-memory BTF as a source (generated samples, native v1 stores). The
// Btf must outlive the source; `signature` identifies its content.
std::unique_ptr<BtfSource> memorySource(const lobe::Btf& btf, std::string format,
                                        std::uint64_t signature);
// The same, owning the Btf.
std::unique_ptr<BtfSource> ownedMemorySource(lobe::Btf btf, std::string format,
                                             std::uint64_t signature);

// ---- Layout readers (used by openSource; also called directly by tests) ----

// UBO2003 (.jpg/.png sRGB), UTIA (.png sRGB or .exr XYZ) and ATRIUM (.hdr)
// folders. Throws InputError for an empty folder, a missing pair, mixed image
// sizes, an unreadable image or duplicate pairs; names outside the pattern
// are skipped with a warning when the other images are complete.
std::unique_ptr<BtfSource> openImageFolder(const std::string& dir, const ReadOptions& options = {});

// One image file name of a folder layout, parsed (docs/FORMATS.md):
//   UBO2003/ATRIUM "NNNNN tlTTT plPPP tvTTT pvPPP.ext", UTIA "tlTTT_plPPP_tvTTT_pvPPP.ext".
struct ImageName {
  enum class Style { Bonn, Utia } style = Style::Bonn;
  int index = -1;  // the Bonn 5-digit prefix (meaning unconfirmed; never used for order)
  int thetaL = 0, phiL = 0, thetaV = 0, phiV = 0;  // whole degrees
  std::string extension;                           // lower case, without the dot
};
// Returns false for a name outside both patterns (no exception; fuzzed).
bool parseImageName(std::string_view fileName, ImageName& out);
// "tvTTT_pvPPP" view folder names; returns false outside the pattern.
bool parseViewFolderName(std::string_view folderName, int& thetaV, int& phiV);

// A Bonn UBO2014 `.btf` file (DFMF, FMF12, FMF06, BDI; PVF is refused with a
// clear error). The file is memory mapped.
std::unique_ptr<BtfSource> openUbo2014(const std::string& path, const ReadOptions& options = {});
// The same parser over bytes in memory (the fuzz target's entry); `name` is
// used in messages. The bytes must outlive the source.
std::unique_ptr<BtfSource> openUbo2014Bytes(const std::uint8_t* data, std::size_t size,
                                            const std::string& name,
                                            const ReadOptions& options = {});
// True if the file starts with one of the UBO2014 signatures.
bool looksLikeUbo2014(const std::string& path);

}  // namespace lobe::io
