// The synthetic materials: determinism, value ranges, and the measured-BTF
// effects they must carry (cast shadows, highlights, colour, parallax).

#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"

namespace {

using lobe::Btf;
using lobe::Direction;
using lobe::Sampling;
using lobe::synth::generate;
using lobe::synth::MaterialSpec;

// A few UBO2003 directions (one per ring plus extra azimuths) keep tests fast.
Sampling smallSampling() {
  const std::vector<Direction> all = Sampling::ubo2003Directions();
  std::vector<Direction> dirs;
  for (int i : {0, 1, 7, 19, 37, 57, 63, 69}) dirs.push_back(all[i]);
  return Sampling(dirs, dirs);
}

// The full 32 x 32 UBO2003 default, generated once (about 2 s on 2 cores).
const Btf& defaultMaterial() {
  static const Btf btf = generate(MaterialSpec{});
  return btf;
}

bool sameBytes(const Btf& a, const Btf& b) {
  return a.data().size() == b.data().size() &&
         std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

float luminance(const Btf& b, int t, int k) {
  return 0.2126f * b.at(t, k, 0) + 0.7152f * b.at(t, k, 1) + 0.0722f * b.at(t, k, 2);
}

std::vector<float> image(const Btf& b, int k) {
  std::vector<float> out(b.texelCount());
  for (int t = 0; t < b.texelCount(); ++t) out[t] = luminance(b, t, k);
  return out;
}

float median(std::vector<float> v) {
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

TEST(Synth, NamesIncludeThePresetsOthersRelyOn) {
  const auto names = lobe::synth::materialNames();
  for (const char* n : {"default", "fabric", "black", "hdr"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
}

TEST(Synth, DefaultIsThe32x32Ubo2003Sample) {
  const Btf& b = defaultMaterial();
  EXPECT_EQ(b.width(), 32);
  EXPECT_EQ(b.height(), 32);
  EXPECT_EQ(b.pairCount(), 81 * 81);
}

TEST(Synth, SameSeedGivesIdenticalBytesOnAnyThreadCount) {
  for (const char* name : {"default", "fabric", "hdr"}) {
    const MaterialSpec spec{name, 16, 12, 7};
    const Btf many = generate(spec, smallSampling());
    Btf one;
    tbb::task_arena(1).execute([&] { one = generate(spec, smallSampling()); });
    EXPECT_TRUE(sameBytes(many, one)) << name;
    EXPECT_TRUE(sameBytes(many, generate(spec, smallSampling()))) << name;
    MaterialSpec other = spec;
    other.seed = 8;
    EXPECT_FALSE(sameBytes(many, generate(other, smallSampling()))) << name;
  }
}

TEST(Synth, ValuesAreFiniteAndNonNegative) {
  for (const auto& name : lobe::synth::materialNames()) {
    const Btf b = generate({name, 16, 16, 3}, smallSampling());
    for (float v : b.data()) {
      ASSERT_TRUE(std::isfinite(v)) << name;
      ASSERT_GE(v, 0.0f) << name;
    }
  }
  for (float v : defaultMaterial().data()) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f);
}

TEST(Synth, ShadowsAreNotExactlyZero) {
  // The ambient term keeps every upper-hemisphere value positive.
  for (const char* name : {"default", "fabric"}) {
    const Btf b = generate({name, 16, 16, 3}, smallSampling());
    EXPECT_GT(*std::min_element(b.data().begin(), b.data().end()), 0.0f) << name;
  }
}

TEST(Synth, BlackIsAllZero) {
  const Btf b = generate({"black", 8, 4, 1}, smallSampling());
  EXPECT_EQ(b.texelCount(), 32);
  for (float v : b.data()) ASSERT_EQ(v, 0.0f);
}

TEST(Synth, HdrSpansTwelveDecades) {
  const Btf b = generate({"hdr", 32, 32, 5}, smallSampling());
  float lo = INFINITY, hi = 0.0f;
  for (float v : b.data()) {
    ASSERT_TRUE(std::isfinite(v));
    if (v > 0.0f) lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_LT(lo, 1e-5f);
  EXPECT_GT(hi, 1e5f);
}

TEST(Synth, DefaultHasCastShadowsUnderGrazingLight) {
  // Texels lit well from above (at least half the median) that fall below 5 %
  // of that under a 75-degree light, at each of its 24 azimuths. With the
  // shadow ray removed (attached shadows only, n.l <= 0) this fraction
  // measured 10-14 % over seeds 1-3; with cast shadows it is 18-22 %, so 16 %
  // separates the two.
  const Btf& b = defaultMaterial();
  const Sampling& s = b.sampling();
  const std::vector<float> top = image(b, s.pairIndex(0, 0));
  const float topMedian = median(top);
  for (int l = 0; l < s.lightCount(); ++l) {
    if (std::lround(s.lights()[l].thetaDeg) != 75) continue;
    const std::vector<float> grazing = image(b, s.pairIndex(l, 0));
    int shadowed = 0;
    for (int t = 0; t < b.texelCount(); ++t)
      if (top[t] > 0.5f * topMedian && grazing[t] < 0.05f * top[t]) ++shadowed;
    EXPECT_GT(shadowed, 0.16 * b.texelCount()) << "light phi " << s.lights()[l].phiDeg;
  }
}

TEST(Synth, DefaultHasSpecularHighlights) {
  // A glossy lobe puts some pairs of a texel far above its typical value.
  const Btf& b = defaultMaterial();
  float best = 0.0f;
  std::vector<float> rho(b.pairCount());
  for (int t = 0; t < b.texelCount(); ++t) {
    for (int k = 0; k < b.pairCount(); ++k) rho[k] = luminance(b, t, k);
    const float peak = *std::max_element(rho.begin(), rho.end());
    best = std::max(best, peak / median(rho));
  }
  EXPECT_GT(best, 20.0f);
}

// Share of texels lit well from above (at least half the median) that fall
// below 5 % of that under the 75-degree light of azimuth phi, and the largest
// peak-to-median ratio of a texel's luminance over all pairs.
double grazingShadowShare(const Btf& b, int phiDeg) {
  const Sampling& s = b.sampling();
  const std::vector<float> top = image(b, s.pairIndex(0, 0));
  const float topMedian = median(top);
  for (int l = 0; l < s.lightCount(); ++l) {
    if (std::lround(s.lights()[l].thetaDeg) != 75 || std::lround(s.lights()[l].phiDeg) != phiDeg)
      continue;
    const std::vector<float> grazing = image(b, s.pairIndex(l, 0));
    int shadowed = 0;
    for (int t = 0; t < b.texelCount(); ++t)
      if (top[t] > 0.5f * topMedian && grazing[t] < 0.05f * top[t]) ++shadowed;
    return double(shadowed) / b.texelCount();
  }
  return -1.0;
}

float peakToMedian(const Btf& b) {
  float best = 0.0f;
  std::vector<float> rho(b.pairCount());
  for (int t = 0; t < b.texelCount(); ++t) {
    for (int k = 0; k < b.pairCount(); ++k) rho[k] = luminance(b, t, k);
    best = std::max(best, *std::max_element(rho.begin(), rho.end()) / median(rho));
  }
  return best;
}

TEST(Synth, StudsCastLongerShadowsAndSharperHighlightsThanTheLeather) {
  // The studs are the benchmark material for cast shadows and glossy
  // highlights: both must be stronger than the leather's, by a margin.
  const Btf& leather = defaultMaterial();
  const Btf studs = generate({"studs", 32, 32, 1});
  for (int phi : {0, 90, 180, 270}) {
    const double l = grazingShadowShare(leather, phi), s = grazingShadowShare(studs, phi);
    ASSERT_GE(l, 0.0) << phi;
    EXPECT_GT(s, 1.3 * l) << "light phi " << phi << ": studs " << s << ", leather " << l;
  }
  const float l = peakToMedian(leather), s = peakToMedian(studs);
  EXPECT_GT(s, 2.0f * l) << "studs " << s << ", leather " << l;
}

TEST(Synth, PerturbChangesValuesAtRoundingOnly) {
  Btf a = generate({"default", 8, 8, 1}, smallSampling());
  const Btf original = a;
  lobe::synth::perturb(a, 3);
  std::size_t changed = 0;
  for (std::size_t i = 0; i < a.data().size(); ++i) {
    const float x = original.data()[i], y = a.data()[i];
    ASSERT_LE(std::abs(y - x), 2.5e-7f * std::abs(x)) << i;
    changed += x != y;
  }
  EXPECT_GT(changed, a.data().size() / 4);
  Btf b = original;
  lobe::synth::perturb(b, 3);
  EXPECT_TRUE(sameBytes(a, b));
  lobe::synth::perturb(b, 0);
  EXPECT_TRUE(sameBytes(a, b));
  Btf c = original;
  lobe::synth::perturb(c, 4);
  EXPECT_FALSE(sameBytes(a, c));
}

TEST(Synth, ColourVariesOverTheSurface) {
  for (const char* name : {"default", "fabric"}) {
    const Btf b = name == std::string("default") ? defaultMaterial()
                                                 : generate({name, 32, 32, 1}, smallSampling());
    float chromaLo = 1.0f, chromaHi = 0.0f, lumLo = INFINITY, lumHi = 0.0f;
    for (int t = 0; t < b.texelCount(); ++t) {
      const float r = b.at(t, 0, 0), g = b.at(t, 0, 1), bl = b.at(t, 0, 2);
      const float chroma = r / (r + g + bl);
      chromaLo = std::min(chromaLo, chroma);
      chromaHi = std::max(chromaHi, chroma);
      lumLo = std::min(lumLo, luminance(b, t, 0));
      lumHi = std::max(lumHi, luminance(b, t, 0));
    }
    EXPECT_GT(chromaHi - chromaLo, 0.03f) << name;
    EXPECT_GT(lumHi, 1.5f * lumLo) << name;
  }
}

// Normalised cross-correlation of b with a shifted by (dx, dy), wrapped.
double correlation(const std::vector<float>& a, const std::vector<float>& b, int w, int h, int dx,
                   int dy) {
  double ma = 0, mb = 0;
  for (int i = 0; i < w * h; ++i) ma += a[i], mb += b[i];
  ma /= w * h;
  mb /= w * h;
  double ab = 0, aa = 0, bb = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double va = a[((y - dy + h) % h) * w + (x - dx + w) % w] - ma, vb = b[y * w + x] - mb;
      ab += va * vb, aa += va * va, bb += vb * vb;
    }
  return ab / std::sqrt(aa * bb);
}

TEST(Synth, TexelsShiftWithTheView) {
  // Parallax: at a 75-degree view the texture seen from above reappears
  // shifted towards the view azimuth (the view ray lands on x - t v).
  const Btf& b = defaultMaterial();
  const Sampling& s = b.sampling();
  const std::vector<float> top = image(b, s.pairIndex(0, 0));
  for (int v = 0; v < s.viewCount(); ++v) {
    const Direction& d = s.views()[v];
    if (std::lround(d.thetaDeg) != 75 || std::lround(d.phiDeg) % 90 != 0) continue;
    const std::vector<float> seen = image(b, s.pairIndex(0, v));
    int bestX = 0, bestY = 0;
    double best = -2.0;
    for (int dy = -6; dy <= 6; ++dy)
      for (int dx = -6; dx <= 6; ++dx) {
        const double c = correlation(top, seen, b.width(), b.height(), dx, dy);
        if (c > best) best = c, bestX = dx, bestY = dy;
      }
    const int along = int(std::lround(bestX * d.w.x() + bestY * d.w.y()));
    EXPECT_GE(along, 2) << "view phi " << d.phiDeg;
    EXPECT_GT(best, correlation(top, seen, b.width(), b.height(), 0, 0) + 0.1)
        << "view phi " << d.phiDeg;
  }
}

TEST(Synth, RejectsUnknownNamesAndBadSizes) {
  EXPECT_THROW(generate({"velvet", 8, 8, 1}, smallSampling()), lobe::InputError);
  EXPECT_THROW(generate({"default", 0, 8, 1}, smallSampling()), lobe::InputError);
  EXPECT_THROW(generate({"default", 8, 100000, 1}, smallSampling()), lobe::InputError);
  EXPECT_THROW(generate({"default", 8, 8, 1}, Sampling()), lobe::InputError);
}

}  // namespace
