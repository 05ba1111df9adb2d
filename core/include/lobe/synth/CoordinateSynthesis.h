#pragma once
// Section 6.3's coordinate map S for surfaces larger than the sample: every
// surface texel p stores the sample texel S(p) it shows, synthesized so that
// the surface looks like the material without repeating; the renderer and the
// exported shaders read the parameter textures through S (docs/MODEL.md,
// docs/EXPORT.md "Texture synthesis").
//
// The algorithm is the parallel, multi-resolution synthesis of Lefebvre & Hoppe
// (SIGGRAPH 2005) in appearance space (Lefebvre & Hoppe, SIGGRAPH 2006):
//
//   1. Appearance features: each sample texel's reflectance rho(l, v) at a fixed
//      set of 81 pairs (9 lights x 9 views: the normal and rings at 35 and 65
//      degrees), RGB, projected on its first few principal components, so that
//      shadows and highlights at every light and view count, not one image
//      (appearanceFeatures; from fitted parameters or measured data).
//   2. A Gaussian stack of the features (not a pyramid: every level keeps the
//      sample's size; level l averages h_l x h_l texels, h_l = 2^(L - l),
//      2^L >= the sample's longer edge), wrapped at the edges: the sample tiles.
//   3. From level 0 (S = (0, 0), spacing h_0 >= the sample) to level L (spacing
//      1, the requested size): upsample S (child 2q + d = parent q + h_l d),
//      jitter it (by floor(h_l r zeta + 1/2), zeta uniform in [-1, 1]^2 hashed
//      from the seed, the level and the texel), then correct it in `passes`
//      passes of 4 sub-passes (texels of one parity of x and y each): every
//      texel takes, among the k-coherent candidates of its 3 x 3 neighbours
//      (u = S(p + d) - h_l d and the k - 1 = 3 sample texels whose 5 x 5
//      neighbourhoods are nearest to u's, precomputed per level), the one whose
//      5 x 5 neighbourhood at spacing h_l best matches the surface's, keeping
//      its own coordinate on ties. A candidate's distance grows with how much
//      more often than uniformly the surface already shows it (histogram
//      preservation, Kopf et al. 2007), so the surface keeps the sample's mean
//      and variance; the counts are live within a sub-pass (its texels choose
//      in a fixed row-major order, each seeing the choices before it; the
//      distances are computed in parallel). Coherence stops at the sample's edges: a
//      candidate u that wraps around the sample is replaced by its similar
//      texels, so that patches cannot grow into the (seamless) tiling itself.
//
// The result is a pure function of (features, settings): the jitter is hashed,
// and each sub-pass reads the previous one's map, so thread counts do not
// change it. Periodic maps wrap the surface's neighbourhoods at its edges, so
// the map itself tiles without seams; other maps clamp them.

#include <cstdint>
#include <vector>

#include "lobe/model/ParameterLayout.h"

namespace lobe {
class Btf;
}

namespace lobe::synth {

// Per-texel feature vectors, texel-major (dims floats per texel, row y * width + x).
struct FeatureImage {
  int width = 0, height = 0, dims = 0;
  std::vector<float> values;
  const float* at(int x, int y) const {
    return values.data() + (std::size_t(y) * std::size_t(width) + std::size_t(x)) * dims;
  }
};

// The first `components` principal components of each texel's reflectance at the
// feature pairs: from one level of fitted parameters (texel-major, layout.size()
// numbers per texel) or from measured data (every ceil(K / 81)-th of its pairs).
FeatureImage appearanceFeatures(const ParameterLayout& layout, int width, int height,
                                const double* params, int components = 8);
FeatureImage appearanceFeatures(const Btf& btf, int components = 8);
// The same from any per-texel values: texels x inputs, row-major (for example a few
// measured pairs read from a store).
FeatureImage principalFeatures(int width, int height, int inputs, const std::vector<double>& rows,
                               int components = 8);

struct SynthesisSettings {
  int width = 0, height = 0;  // the surface, in sample texels (1..16384 each)
  std::uint64_t seed = 1;
  bool periodic = true;
  int passes = 2;       // correction passes per level
  double jitter = 0.5;  // r: jitter amplitude in units of the level's spacing
  int coherence = 4;    // k of the k-coherent candidates
  // Histogram weight (Kopf et al. 2007): a candidate's neighbourhood distance is
  // multiplied by 1 + histogram * max(0, uses / expected uses - 1), `uses`
  // counting the choices made so far (live counts, the texel itself included).
  double histogram = 3.0;
};

// S: sample texel coordinates per surface texel, x and y interleaved, row-major,
// v = 0 the top row like every texture of the project.
struct CoordinateMap {
  int width = 0, height = 0;              // surface texels
  int sampleWidth = 0, sampleHeight = 0;  // the sample (the parameters' finest level)
  bool periodic = true;
  std::vector<std::uint16_t> xy;
  int x(int px, int py) const { return xy[2 * (std::size_t(py) * std::size_t(width) + px)]; }
  int y(int px, int py) const { return xy[2 * (std::size_t(py) * std::size_t(width) + px) + 1]; }
};

// Throws InputError for a size outside 1..16384, a sample larger than 65535 texels
// along an edge, an empty feature image, or passes, jitter or coherence out of
// range (0..8, [0, 1], 1..8, 0..100).
CoordinateMap synthesizeCoordinates(const FeatureImage& sample, const SynthesisSettings& settings);

// Plain tiling as a map: S(p) = p mod the sample's size (the baseline).
CoordinateMap tiledCoordinates(int sampleWidth, int sampleHeight, int width, int height);

// The mips of S for a parameter chain of `levels` mips (mip m of the sample is
// max(1, size >> m)): mip m of the surface is max(1, size >> m) texels, and its
// texel q shows texel floor(S(2^m q) / 2^m) of the sample's mip m, the mip-m
// texel that holds S's sample at q's first finest texel. Mip 0 is `map`.
std::vector<CoordinateMap> coordinateMips(const CoordinateMap& map, int levels);

// The repetition metric: the normalised autocorrelation of a width x height image
// (one value per texel, row-major) at the lags (px, 0) and (0, py), wrapped at the
// edges; the larger of the two. Plain tiling of a px x py sample gives 1.
double periodAutocorrelation(const std::vector<float>& image, int width, int height, int px,
                             int py);

}  // namespace lobe::synth
