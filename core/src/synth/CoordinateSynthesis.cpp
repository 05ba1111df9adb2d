// Section 6.3's coordinate map S (synth/CoordinateSynthesis.h says the algorithm:
// Lefebvre & Hoppe 2005 in the appearance space of Lefebvre & Hoppe 2006).

#include "lobe/synth/CoordinateSynthesis.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "lobe/btf/Btf.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/util/Error.h"

namespace lobe::synth {

namespace {

// ---- appearance features -------------------------------------------------------

// The 9 feature directions: the normal and rings of 4 azimuths at 35 and 65 degrees.
std::vector<Eigen::Vector3d> featureDirections() {
  std::vector<Eigen::Vector3d> d{Eigen::Vector3d::UnitZ()};
  for (double theta : {35.0, 65.0})
    for (int a = 0; a < 4; ++a) {
      const double t = theta * std::numbers::pi / 180.0,
                   p = (45.0 + 90.0 * a) * std::numbers::pi / 180.0;
      d.emplace_back(std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t));
    }
  return d;
}

}  // namespace

FeatureImage principalFeatures(int width, int height, int inputs, const std::vector<double>& rows,
                               int components) {
  if (width < 1 || height < 1 || inputs < 1 || rows.size() != std::size_t(width) * height * inputs)
    throw InputError("synthesis: " + std::to_string(rows.size()) + " feature inputs are not " +
                     std::to_string(width) + "x" + std::to_string(height) + " texels of " +
                     std::to_string(inputs));
  const int n = width * height;
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> X(
      rows.data(), n, inputs);
  const Eigen::RowVectorXd mean = X.colwise().mean();
  const Eigen::MatrixXd centred = X.rowwise() - mean;
  const Eigen::MatrixXd covariance = centred.transpose() * centred / double(std::max(1, n));
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(covariance);
  const int d = std::clamp(components, 1, inputs);
  // Eigen sorts eigenvalues ascending: the last d columns, largest first.
  Eigen::MatrixXd basis(inputs, d);
  for (int c = 0; c < d; ++c) basis.col(c) = eigen.eigenvectors().col(inputs - 1 - c);
  const Eigen::MatrixXd projected = centred * basis;
  FeatureImage f{width, height, d, std::vector<float>(std::size_t(n) * std::size_t(d))};
  for (int t = 0; t < n; ++t)
    for (int c = 0; c < d; ++c) f.values[std::size_t(t) * d + c] = float(projected(t, c));
  return f;
}

namespace {

// ---- synthesis -----------------------------------------------------------------

std::uint64_t mix(std::uint64_t z) {  // splitmix64's finaliser
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Uniform in [-1, 1], hashed from (seed, level, texel, axis).
double zeta(std::uint64_t seed, int level, int x, int y, int axis) {
  std::uint64_t h = mix(seed ^ 0x9e3779b97f4a7c15ull);
  h = mix(h ^ std::uint64_t(level) * 0x100000001b3ull);
  h = mix(h ^ (std::uint64_t(std::uint32_t(x)) << 32 | std::uint32_t(y)));
  h = mix(h ^ std::uint64_t(axis));
  return double(h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

int wrap(int v, int n) {
  const int r = v % n;
  return r < 0 ? r + n : r;
}

constexpr int kRadius = 2;  // 5 x 5 neighbourhoods
constexpr int kTaps = (2 * kRadius + 1) * (2 * kRadius + 1);

// One level of the Gaussian stack: the features averaged over h x h texels,
// wrapped (the sample tiles).
FeatureImage stackLevel(const FeatureImage& f, int h) {
  if (h <= 1) return f;
  const int W = f.width, H = f.height, D = f.dims;
  const int lo = -(h / 2), hi = lo + h;  // the window [lo, hi)
  FeatureImage rowsDone = f, out = f;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float* o = rowsDone.values.data() + (std::size_t(y) * W + x) * D;
      std::fill(o, o + D, 0.0f);
      for (int d = lo; d < hi; ++d) {
        const float* s = f.at(wrap(x + d, W), y);
        for (int c = 0; c < D; ++c) o[c] += s[c] / float(h);
      }
    }
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      float* o = out.values.data() + (std::size_t(y) * W + x) * D;
      std::fill(o, o + D, 0.0f);
      for (int d = lo; d < hi; ++d) {
        const float* s = rowsDone.at(x, wrap(y + d, H));
        for (int c = 0; c < D; ++c) o[c] += s[c] / float(h);
      }
    }
  return out;
}

// The 5 x 5 neighbourhood of sample texel u at spacing h, as one vector.
void sampleNeighbourhood(const FeatureImage& e, int ux, int uy, int h, float* out) {
  for (int dy = -kRadius; dy <= kRadius; ++dy)
    for (int dx = -kRadius; dx <= kRadius; ++dx) {
      const float* s = e.at(wrap(ux + h * dx, e.width), wrap(uy + h * dy, e.height));
      out = std::copy(s, s + e.dims, out);
    }
}

struct Level {
  FeatureImage stack;                 // features at this level's spacing
  std::vector<float> neighbourhoods;  // kTaps * dims per sample texel
  std::vector<std::int32_t> similar;  // k per sample texel: itself, then the nearest
};

Level makeLevel(const FeatureImage& features, int h, int k) {
  Level L;
  L.stack = stackLevel(features, h);
  const int n = features.width * features.height, D = features.dims, N = kTaps * D;
  L.neighbourhoods.resize(std::size_t(n) * N);
  for (int t = 0; t < n; ++t)
    sampleNeighbourhood(L.stack, t % features.width, t / features.width, h,
                        L.neighbourhoods.data() + std::size_t(t) * N);
  L.similar.assign(std::size_t(n) * k, 0);
  // Large samples search a fixed, hashed subset of 4096 texels for the similar sets.
  const int pool = std::min(n, 4096);
  tbb::parallel_for(tbb::blocked_range<int>(0, n), [&](const tbb::blocked_range<int>& r) {
    std::vector<std::pair<float, int>> best;
    for (int t = r.begin(); t != r.end(); ++t) {
      best.assign(std::size_t(k - 1), {std::numeric_limits<float>::max(), t});
      const float* a = L.neighbourhoods.data() + std::size_t(t) * N;
      for (int i = 0; i < pool; ++i) {
        const int u = pool == n ? i : int(mix(std::uint64_t(i) + 77) % std::uint64_t(n));
        if (u == t) continue;
        const float* b = L.neighbourhoods.data() + std::size_t(u) * N;
        float d = 0.0f;
        for (int c = 0; c < N; ++c) d += (a[c] - b[c]) * (a[c] - b[c]);
        if (k > 1 && d < best.back().first) {
          best.back() = {d, u};
          std::sort(best.begin(), best.end());
        }
      }
      L.similar[std::size_t(t) * k] = t;
      for (int i = 1; i < k; ++i)
        L.similar[std::size_t(t) * k + i] = best[std::size_t(i - 1)].second;
    }
  });
  return L;
}

struct Map {
  int width = 0, height = 0;
  std::vector<std::int32_t> x, y;  // sample coordinates
  std::size_t index(int px, int py) const { return std::size_t(py) * width + px; }
};

}  // namespace

FeatureImage appearanceFeatures(const ParameterLayout& layout, int width, int height,
                                const double* params, int components) {
  if (width < 1 || height < 1) throw InputError("synthesis: an empty parameter level");
  const std::vector<Eigen::Vector3d> dirs = featureDirections();
  const int pairs = int(dirs.size() * dirs.size()), inputs = 3 * pairs;
  std::vector<double> rows(std::size_t(width) * height * inputs);
  tbb::parallel_for(0, width * height, [&](int t) {
    const double* x = params + std::size_t(t) * std::size_t(layout.size());
    double* row = rows.data() + std::size_t(t) * inputs;
    for (const Eigen::Vector3d& v : dirs)
      for (const Eigen::Vector3d& l : dirs) {
        const Eigen::Vector3d rho = model::evaluate(layout, x, l, v);
        row[0] = rho.x(), row[1] = rho.y(), row[2] = rho.z();
        row += 3;
      }
  });
  return principalFeatures(width, height, inputs, rows, components);
}

FeatureImage appearanceFeatures(const Btf& btf, int components) {
  if (btf.texelCount() < 1 || btf.pairCount() < 1) throw InputError("synthesis: an empty BTF");
  const int step = (btf.pairCount() + 80) / 81;
  std::vector<int> picked;
  for (int k = 0; k < btf.pairCount(); k += step) picked.push_back(k);
  const int inputs = 3 * int(picked.size());
  std::vector<double> rows(std::size_t(btf.texelCount()) * inputs);
  for (int t = 0; t < btf.texelCount(); ++t)
    for (std::size_t i = 0; i < picked.size(); ++i)
      for (int c = 0; c < 3; ++c)
        rows[std::size_t(t) * inputs + 3 * i + c] = btf.at(t, picked[i], c);
  return principalFeatures(btf.width(), btf.height(), inputs, rows, components);
}

CoordinateMap synthesizeCoordinates(const FeatureImage& sample, const SynthesisSettings& s) {
  if (s.width < 1 || s.height < 1 || s.width > 16384 || s.height > 16384)
    throw InputError("synthesis: the surface must be 1..16384 texels each way, got " +
                     std::to_string(s.width) + "x" + std::to_string(s.height));
  if (sample.width < 1 || sample.height < 1 || sample.dims < 1 ||
      sample.values.size() != std::size_t(sample.width) * sample.height * sample.dims)
    throw InputError("synthesis: an empty or inconsistent feature image");
  if (sample.width > 65535 || sample.height > 65535)
    throw InputError("synthesis: the sample must be at most 65535 texels each way");
  if (s.passes < 0 || s.passes > 8 || !(s.jitter >= 0.0 && s.jitter <= 1.0) || s.coherence < 1 ||
      s.coherence > 8 || !(s.histogram >= 0.0 && s.histogram <= 100.0))
    throw InputError("synthesis: passes 0..8, jitter in [0, 1], coherence 1..8, histogram 0..100");
  const int W = sample.width, H = sample.height, D = sample.dims, N = kTaps * D, k = s.coherence;
  int L = 0;
  while ((1 << L) < std::max(W, H)) ++L;

  Map S;  // level 0: one texel per 2^L surface texels, all at (0, 0)
  S.width = (s.width + (1 << L) - 1) >> L;
  S.height = (s.height + (1 << L) - 1) >> L;
  S.x.assign(std::size_t(S.width) * S.height, 0);
  S.y = S.x;
  for (int level = 0; level <= L; ++level) {
    const int h = 1 << (L - level);
    const int shift = L - level;
    if (level > 0) {  // upsample: child 2q + d = parent q + h d
      Map up;
      up.width = level == L ? s.width : (s.width + (1 << shift) - 1) >> shift;
      up.height = level == L ? s.height : (s.height + (1 << shift) - 1) >> shift;
      up.x.resize(std::size_t(up.width) * up.height);
      up.y.resize(up.x.size());
      for (int py = 0; py < up.height; ++py)
        for (int px = 0; px < up.width; ++px) {
          const std::size_t parent =
              S.index(std::min(px / 2, S.width - 1), std::min(py / 2, S.height - 1));
          up.x[up.index(px, py)] = wrap(S.x[parent] + h * (px & 1), W);
          up.y[up.index(px, py)] = wrap(S.y[parent] + h * (py & 1), H);
        }
      S = std::move(up);
    }
    for (int py = 0; py < S.height; ++py)  // jitter
      for (int px = 0; px < S.width; ++px) {
        const std::size_t i = S.index(px, py);
        S.x[i] =
            wrap(S.x[i] + int(std::floor(h * s.jitter * zeta(s.seed, level, px, py, 0) + 0.5)), W);
        S.y[i] =
            wrap(S.y[i] + int(std::floor(h * s.jitter * zeta(s.seed, level, px, py, 1) + 0.5)), H);
      }
    // Where the spacing spans the whole sample every stack texel is the mean: nothing
    // to correct, the jitter alone places the coarse coordinates.
    if (h >= std::max(W, H) || s.passes == 0) continue;
    const Level E = makeLevel(sample, h, k);
    auto neighbour = [&](const Map& m, int px, int py, int dx, int dy) -> std::size_t {
      int qx = px + dx, qy = py + dy;
      if (s.periodic) {
        qx = wrap(qx, m.width), qy = wrap(qy, m.height);
      } else {
        qx = std::clamp(qx, 0, m.width - 1), qy = std::clamp(qy, 0, m.height - 1);
      }
      return m.index(qx, qy);
    };
    for (int pass = 0; pass < s.passes; ++pass)
      for (int sub = 0; sub < 4; ++sub) {
        const Map before = S;
        // Histogram preservation (Kopf et al. 2007): a texel the surface already
        // shows more often than a uniform use would costs more, so the surface keeps
        // the sample's mean and variance instead of favouring its typical texels.
        // The counts are live: the texels of a sub-pass choose in a fixed order
        // (row-major, bands of rows), each seeing the choices made before it, so
        // that many texels cannot jump onto the same under-used texel at once (with
        // the counts of the previous sub-pass a stronger weight overshoots). The
        // neighbourhood distances, the expensive part, are computed in parallel.
        std::vector<float> uses(std::size_t(W) * H, 0.0f);
        for (std::size_t i = 0; i < before.x.size(); ++i)
          uses[std::size_t(before.y[i]) * W + before.x[i]] += 1.0f;
        const float expected = float(before.x.size()) / float(W * H);
        const int perTexel = 1 + 9 * k;  // itself, then k per 3 x 3 neighbour
        const int columns = (S.width - (sub & 1) + 1) / 2;
        const int bandRows = 16;
        std::vector<std::int32_t> candidates(std::size_t(bandRows) * columns * perTexel);
        std::vector<float> distances(candidates.size());
        std::vector<std::uint8_t> counts(std::size_t(bandRows) * columns);
        for (int row0 = sub >> 1; row0 < S.height; row0 += 2 * bandRows) {
          const int rows = std::min(bandRows, (S.height - row0 + 1) / 2);
          tbb::parallel_for(0, rows, [&](int r) {
            const int py = row0 + 2 * r;
            std::vector<float> target(static_cast<std::size_t>(N));
            for (int c = 0; c < columns; ++c) {
              const int px = (sub & 1) + 2 * c;
              // The surface's neighbourhood: the features its neighbours show.
              float* o = target.data();
              for (int dy = -kRadius; dy <= kRadius; ++dy)
                for (int dx = -kRadius; dx <= kRadius; ++dx) {
                  const std::size_t q = neighbour(before, px, py, dx, dy);
                  const float* f = E.stack.at(before.x[q], before.y[q]);
                  o = std::copy(f, f + D, o);
                }
              const std::size_t slot = std::size_t(r) * columns + c;
              std::int32_t* cand = candidates.data() + slot * perTexel;
              int n = 0;
              const std::size_t self = before.index(px, py);
              cand[n++] = before.y[self] * W + before.x[self];
              for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                  const std::size_t q = neighbour(before, px, py, dx, dy);
                  const int ux = before.x[q] - h * dx, uy = before.y[q] - h * dy;
                  const int u = wrap(uy, H) * W + wrap(ux, W);
                  // Coherence does not continue across the sample's edge: the sample
                  // tiles without a seam, so a patch that did would grow into the
                  // tiling itself (a perfect match) and repeat at its period. Only
                  // the texels similar to the wrapped one stay candidates there.
                  const bool wraps = ux < 0 || ux >= W || uy < 0 || uy >= H;
                  for (int i = wraps ? 1 : 0; i < k; ++i)
                    cand[n++] = E.similar[std::size_t(u) * k + i];
                }
              counts[slot] = std::uint8_t(n);
              for (int i = 0; i < n; ++i) {
                const float* b = E.neighbourhoods.data() + std::size_t(cand[i]) * N;
                float d = 0.0f;
                for (int t = 0; t < N; ++t) d += (target[t] - b[t]) * (target[t] - b[t]);
                distances[slot * perTexel + i] = d;
              }
            }
          });
          for (int r = 0; r < rows; ++r)
            for (int c = 0; c < columns; ++c) {
              const std::size_t slot = std::size_t(r) * columns + c;
              const std::int32_t* cand = candidates.data() + slot * perTexel;
              const float* dist = distances.data() + slot * perTexel;
              uses[std::size_t(cand[0])] -= 1.0f;  // this texel's own use, decided anew
              int best = cand[0];
              float bestError = std::numeric_limits<float>::max();
              for (int i = 0; i < counts[slot]; ++i) {
                const float over =
                    std::max(0.0f, (uses[std::size_t(cand[i])] + 1.0f) / expected - 1.0f);
                const float d = dist[i] * (1.0f + float(s.histogram) * over);
                if (d < bestError) bestError = d, best = cand[i];  // ties keep the first
              }
              uses[std::size_t(best)] += 1.0f;
              const std::size_t self = S.index((sub & 1) + 2 * c, row0 + 2 * r);
              S.x[self] = best % W;
              S.y[self] = best / W;
            }
        }
      }
  }
  CoordinateMap out{s.width, s.height, W, H, s.periodic, {}};
  out.xy.resize(std::size_t(s.width) * s.height * 2);
  for (std::size_t i = 0; i < S.x.size(); ++i) {
    out.xy[2 * i] = std::uint16_t(S.x[i]);
    out.xy[2 * i + 1] = std::uint16_t(S.y[i]);
  }
  return out;
}

CoordinateMap tiledCoordinates(int sampleWidth, int sampleHeight, int width, int height) {
  if (width < 1 || height < 1 || width > 16384 || height > 16384 || sampleWidth < 1 ||
      sampleHeight < 1 || sampleWidth > 65535 || sampleHeight > 65535)
    throw InputError("synthesis: bad tiled map size");
  CoordinateMap m{width, height, sampleWidth, sampleHeight, true, {}};
  m.xy.resize(std::size_t(width) * height * 2);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      m.xy[2 * (std::size_t(y) * width + x)] = std::uint16_t(x % sampleWidth);
      m.xy[2 * (std::size_t(y) * width + x) + 1] = std::uint16_t(y % sampleHeight);
    }
  return m;
}

std::vector<CoordinateMap> coordinateMips(const CoordinateMap& map, int levels) {
  std::vector<CoordinateMap> mips{map};
  for (int m = 1; m < levels; ++m) {
    CoordinateMap c{std::max(1, map.width >> m),
                    std::max(1, map.height >> m),
                    std::max(1, map.sampleWidth >> m),
                    std::max(1, map.sampleHeight >> m),
                    map.periodic,
                    {}};
    c.xy.resize(std::size_t(c.width) * c.height * 2);
    for (int y = 0; y < c.height; ++y)
      for (int x = 0; x < c.width; ++x) {
        const int fx = std::min(x << m, map.width - 1), fy = std::min(y << m, map.height - 1);
        c.xy[2 * (std::size_t(y) * c.width + x)] =
            std::uint16_t(std::min(map.x(fx, fy) >> m, c.sampleWidth - 1));
        c.xy[2 * (std::size_t(y) * c.width + x) + 1] =
            std::uint16_t(std::min(map.y(fx, fy) >> m, c.sampleHeight - 1));
      }
    mips.push_back(std::move(c));
  }
  return mips;
}

double periodAutocorrelation(const std::vector<float>& image, int width, int height, int px,
                             int py) {
  const std::size_t n = std::size_t(width) * height;
  if (width < 1 || height < 1 || image.size() != n)
    throw InputError("synthesis: an image of " + std::to_string(image.size()) + " values is not " +
                     std::to_string(width) + "x" + std::to_string(height));
  double mean = 0.0;
  for (float v : image) mean += v;
  mean /= double(n);
  double variance = 0.0, cx = 0.0, cy = 0.0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double a = image[std::size_t(y) * width + x] - mean;
      variance += a * a;
      cx += a * (image[std::size_t(y) * width + wrap(x + px, width)] - mean);
      cy += a * (image[std::size_t(wrap(y + py, height)) * width + x] - mean);
    }
  if (variance <= 0.0) return 0.0;
  return std::max(cx, cy) / variance;
}

}  // namespace lobe::synth
