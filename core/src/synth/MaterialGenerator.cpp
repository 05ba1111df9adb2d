#include "lobe/synth/MaterialGenerator.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "lobe/util/Error.h"

namespace lobe::synth {
namespace {

using Vec3 = Eigen::Vector3f;
constexpr float kPi = std::numbers::pi_v<float>;

// Map samples per texel edge. Shadow and parallax rays march over the height
// field at sub-texel steps; with one height sample per texel the bilinear
// surface is too coarse for creases and weave gaps to cast shadows.
constexpr int kFine = 4;

// Half-angle (radians) over which a shadow edge fades. A dome light is nearly
// a point, but one texel integrates a patch of surface, so measured shadow
// edges are soft over a few degrees; 4 degrees looks like UBO2003 leather.
const float kPenumbraTan = std::tan(4.0f * kPi / 180.0f);

// Fraction of the macro-surface irradiance that reaches a texel indirectly
// (interreflection and sky). Measured shadows sit at a few percent of the lit
// value, not at zero; 0.12 times the cavity factor below gives 4-12 %.
constexpr float kAmbient = 0.12f;

// ---- Hashing and tileable noise (value noise, Worley 1996) ----

std::uint64_t splitmix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

// Uniform in [0, 1): a pure function of its arguments, so maps are identical
// on every run and thread count.
double hashUnit(std::uint64_t seed, std::uint64_t salt, std::int64_t i, std::int64_t j) {
  std::uint64_t h = splitmix(seed ^ splitmix(salt));
  h = splitmix(h ^ std::uint64_t(i));
  h = splitmix(h ^ (std::uint64_t(j) * 0x632be59bd9b4e019ull));
  return double(h >> 11) * 0x1.0p-53;
}

int wrapIndex(int i, int n) {
  const int r = i % n;
  return r < 0 ? r + n : r;
}

double smoothstep(double e0, double e1, double x) {
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Lattice cells across a tile edge for features about `featureTexels` wide.
int cellsFor(int texels, double featureTexels) {
  return std::max(1, int(std::lround(texels / featureTexels)));
}

class Noise {
 public:
  explicit Noise(std::uint64_t seed) : seed_(seed) {}

  double hash(std::uint64_t salt, std::int64_t i, std::int64_t j) const {
    return hashUnit(seed_, salt, i, j);
  }

  // Value noise in [0, 1] on a cx x cy lattice that wraps over the tile;
  // (u, v) in tile units. Quintic fade keeps the gradient continuous.
  double value(double u, double v, int cx, int cy, std::uint64_t salt) const {
    const double x = u * cx, y = v * cy;
    const double x0 = std::floor(x), y0 = std::floor(y);
    const double tx = fade(x - x0), ty = fade(y - y0);
    const int i0 = wrapIndex(int(x0), cx), j0 = wrapIndex(int(y0), cy);
    const int i1 = (i0 + 1) % cx, j1 = (j0 + 1) % cy;
    const double a = hash(salt, i0, j0), b = hash(salt, i1, j0);
    const double c = hash(salt, i0, j1), d = hash(salt, i1, j1);
    return (a + (b - a) * tx) * (1.0 - ty) + (c + (d - c) * tx) * ty;
  }

  // Fractal sum of `octaves` value noises, each twice as fine; in [0, 1].
  double fbm(double u, double v, int cx, int cy, int octaves, std::uint64_t salt) const {
    double sum = 0.0, norm = 0.0, amp = 1.0;
    for (int o = 0; o < octaves; ++o) {
      sum += amp * value(u, v, cx << o, cy << o, salt + std::uint64_t(o) * 7919);
      norm += amp;
      amp *= 0.5;
    }
    return sum / norm;
  }

  struct Cell {
    double f1, f2;    // distances to the nearest and second feature point (cell units)
    std::int64_t id;  // wrapped index of the nearest cell
  };

  // Tileable Worley noise: one jittered feature point per wrapped cell.
  Cell worley(double u, double v, int cx, int cy, std::uint64_t salt) const {
    const double x = u * cx, y = v * cy;
    const int ix = int(std::floor(x)), iy = int(std::floor(y));
    Cell cell{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), 0};
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const int ci = ix + di, cj = iy + dj;
        const int wi = wrapIndex(ci, cx), wj = wrapIndex(cj, cy);
        // Jitter within [0.1, 0.9] keeps the 3 x 3 search exact for F1.
        const double px = ci + 0.1 + 0.8 * hash(salt, wi, wj);
        const double py = cj + 0.1 + 0.8 * hash(salt + 1, wi, wj);
        const double d = std::hypot(px - x, py - y);
        if (d < cell.f1) {
          cell.f2 = cell.f1;
          cell.f1 = d;
          cell.id = std::int64_t(wj) * cx + wi;
        } else if (d < cell.f2) {
          cell.f2 = d;
        }
      }
    return cell;
  }

 private:
  static double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }
  std::uint64_t seed_;
};

// ---- The surface: maps on a fine grid that wraps over the tile ----

struct Surface {
  int nx = 0, ny = 0;         // fine samples, kFine per texel edge
  std::vector<float> height;  // texel units
  std::vector<Vec3> normal;   // from the height gradient
  std::vector<Vec3> albedo;   // diffuse reflectance
  std::vector<Vec3> sheen;    // sheen colour (zero for non-fabrics)
  std::vector<float> alpha;   // GGX roughness
  std::vector<float> f0;      // Fresnel reflectance at normal incidence
  std::vector<float> cavity;  // ambient factor in [0.35, 1]: low points see less light
  float hMin = 0.0f, hMax = 0.0f;
  float sheenAlpha = 0.35f;

  Surface(int width, int height_) : nx(width * kFine), ny(height_ * kFine) {
    const std::size_t n = std::size_t(nx) * ny;
    height.assign(n, 0.0f);
    normal.assign(n, Vec3::UnitZ());
    albedo.assign(n, Vec3::Zero());
    sheen.assign(n, Vec3::Zero());
    alpha.assign(n, 0.3f);
    f0.assign(n, 0.04f);
    cavity.assign(n, 1.0f);
  }
  std::size_t index(int i, int j) const { return std::size_t(j) * nx + i; }
};

// Bilinear footprint of a point (texel units) on the wrapped fine grid.
struct Bilinear {
  std::size_t i00, i10, i01, i11;
  float w00, w10, w01, w11;
};

Bilinear bilinear(const Surface& s, float x, float y) {
  const float fx = x * kFine - 0.5f, fy = y * kFine - 0.5f;
  const float x0 = std::floor(fx), y0 = std::floor(fy);
  const float tx = fx - x0, ty = fy - y0;
  const int i0 = wrapIndex(int(x0), s.nx), j0 = wrapIndex(int(y0), s.ny);
  const int i1 = i0 + 1 == s.nx ? 0 : i0 + 1, j1 = j0 + 1 == s.ny ? 0 : j0 + 1;
  return {s.index(i0, j0),     s.index(i1, j0), s.index(i0, j1), s.index(i1, j1),
          (1 - tx) * (1 - ty), tx * (1 - ty),   (1 - tx) * ty,   tx * ty};
}

template <class T>
T blend(const std::vector<T>& m, const Bilinear& b) {
  return m[b.i00] * b.w00 + m[b.i10] * b.w10 + m[b.i01] * b.w01 + m[b.i11] * b.w11;
}

float heightAt(const Surface& s, float x, float y) {
  return blend(s.height, bilinear(s, x, y));
}

// Normals, height range and cavity factor, once the height map is set.
void finishSurface(Surface& s) {
  const auto [lo, hi] = std::minmax_element(s.height.begin(), s.height.end());
  s.hMin = *lo;
  s.hMax = *hi;
  const float range = std::max(s.hMax - s.hMin, 1e-6f);
  for (int j = 0; j < s.ny; ++j)
    for (int i = 0; i < s.nx; ++i) {
      // Central differences over two fine cells = 2 / kFine texels.
      const float dhdx =
          (s.height[s.index((i + 1) % s.nx, j)] - s.height[s.index((i + s.nx - 1) % s.nx, j)]) *
          (kFine * 0.5f);
      const float dhdy =
          (s.height[s.index(i, (j + 1) % s.ny)] - s.height[s.index(i, (j + s.ny - 1) % s.ny)]) *
          (kFine * 0.5f);
      const std::size_t k = s.index(i, j);
      s.normal[k] = Vec3(-dhdx, -dhdy, 1.0f).normalized();
      s.cavity[k] = 0.35f + 0.65f * (s.height[k] - s.hMin) / range;
    }
}

template <class F>
void forEachFineSample(Surface& s, F&& f) {
  tbb::parallel_for(tbb::blocked_range<int>(0, s.ny), [&](const tbb::blocked_range<int>& r) {
    for (int j = r.begin(); j < r.end(); ++j)
      for (int i = 0; i < s.nx; ++i) f(s.index(i, j), (i + 0.5) / s.nx, (j + 0.5) / s.ny);
  });
}

Vec3 lerp(const Vec3& a, const Vec3& b, double t) {
  return a + (b - a) * float(t);
}

// Pebble-grain leather: Worley cells (about 5 texels) raised into rounded
// plateaus with creases between them, a fine fBm grain, two-tone regions
// (dark brown and worn tan), per-cell tone jitter, dye pooled in the creases,
// and roughness that is glossy on the tops and matte in the creases.
Surface buildLeather(const MaterialSpec& spec) {
  Surface s(spec.width, spec.height);
  const Noise noise(spec.seed);
  const int cx = cellsFor(spec.width, 5.0), cy = cellsFor(spec.height, 5.0);
  const int rx = cellsFor(spec.width, 16.0), ry = cellsFor(spec.height, 16.0);
  const int gx = cellsFor(spec.width, 2.0), gy = cellsFor(spec.height, 2.0);
  const Vec3 darkBrown(0.28f, 0.13f, 0.06f), wornTan(0.47f, 0.28f, 0.14f);
  forEachFineSample(s, [&](std::size_t k, double u, double v) {
    const Noise::Cell c = noise.worley(u, v, cx, cy, 1);
    const double edge = c.f2 - c.f1;  // 0 on the cell border
    const double plateau = smoothstep(0.0, 0.45, edge);
    const double dome = 1.0 - std::min(c.f1, 1.0);
    const double grain = noise.fbm(u, v, gx, gy, 2, 11) - 0.5;
    s.height[k] = float(1.2 * (0.6 * plateau + 0.4 * dome) + 0.25 * grain);

    const double crease = 1.0 - smoothstep(0.0, 0.22, edge);
    const double region = smoothstep(0.40, 0.60, noise.fbm(u, v, rx, ry, 3, 21));
    const double cellTone = 0.85 + 0.3 * noise.hash(31, c.id, 0);
    const double speckle = 0.9 + 0.2 * noise.fbm(u, v, 2 * gx, 2 * gy, 2, 41);
    s.albedo[k] =
        lerp(darkBrown, wornTan, region) * float(cellTone * speckle * (1.0 - 0.5 * crease));

    const double gloss = noise.fbm(u, v, cx, cy, 2, 51);
    s.alpha[k] = float((0.14 + 0.16 * gloss) * (1.0 - 0.25 * region) + 0.3 * crease);
    s.f0[k] = 0.045f;
  });
  finishSurface(s);
  return s;
}

// Plain weave: indigo warp threads along y and ecru weft threads along x,
// about 4 texels apart, each passing over and under the crossing threads.
// Thread profiles are half-ellipses with slubs (thickness and tone varying
// along the thread) and fibre fuzz. Mostly diffuse, with a sheen lobe and a
// weak, broad specular from the fibre surfaces.
Surface buildFabric(const MaterialSpec& spec) {
  Surface s(spec.width, spec.height);
  const Noise noise(spec.seed);
  // An even thread count makes the over/under pattern tile.
  const int tx = std::max(2, 2 * int(std::lround(spec.width / 8.0)));
  const int ty = std::max(2, 2 * int(std::lround(spec.height / 8.0)));
  const int fx = cellsFor(spec.width, 1.0), fy = cellsFor(spec.height, 1.0);
  const Vec3 indigo(0.06f, 0.09f, 0.24f), ecru(0.62f, 0.57f, 0.46f), gap(0.03f, 0.03f, 0.04f);
  constexpr double kRadius = 0.55, kUndulation = 0.45, kHalfWidth = 0.46;
  const double pi = std::numbers::pi;
  forEachFineSample(s, [&](std::size_t k, double u, double v) {
    const double a = u * tx, b = v * ty;
    const int warp = int(std::floor(a)), weft = int(std::floor(b));
    const double dx = a - warp - 0.5, dy = b - weft - 0.5;
    // Slubs: thickness along the thread, hashed per thread so threads differ.
    const double warpSlub = 0.85 + 0.3 * noise.value(v, 0.5, ty * 2, 1, 100 + warp);
    const double weftSlub = 0.85 + 0.3 * noise.value(u, 0.5, tx * 2, 1, 300 + weft);
    auto profile = [&](double d, double slub) {
      const double r = d / (kHalfWidth * std::min(slub, 1.0));
      return r * r < 1.0 ? std::sqrt(1.0 - r * r) : -1.0;
    };
    const double pw = profile(dx, warpSlub), pf = profile(dy, weftSlub);
    const double floorLevel = -kUndulation - 0.2;
    // Warp i is up over weft j when i + j is even, the weft when it is odd.
    const double hw = pw < 0
                          ? floorLevel
                          : kRadius * warpSlub * pw + kUndulation * std::cos(pi * (b - 0.5 - warp));
    const double hf = pf < 0
                          ? floorLevel
                          : kRadius * weftSlub * pf - kUndulation * std::cos(pi * (a - 0.5 - weft));
    const double fuzz = noise.fbm(u, v, fx, fy, 2, 7) - 0.5;
    s.height[k] = float(std::max({hw, hf, floorLevel}) + 0.08 * fuzz);

    Vec3 colour = gap;
    if (std::max(hw, hf) > floorLevel) {
      const bool warpOnTop = hw >= hf;
      const double tone = 0.85 + 0.3 * noise.hash(warpOnTop ? 61 : 62, warpOnTop ? warp : weft, 0);
      colour = (warpOnTop ? indigo : ecru) * float(tone * (warpOnTop ? warpSlub : weftSlub));
    }
    s.albedo[k] = colour;
    s.sheen[k] = (Vec3::Constant(0.5f) + 0.5f * colour) * 0.6f;
    s.alpha[k] = 0.45f;
    s.f0[k] = 0.035f;
  });
  s.sheenAlpha = 0.35f;
  finishSurface(s);
  return s;
}

// Grey glazed tiles: square tiles about 8 texels across, flat and uniform (one
// grey, one roughness, the same glaze everywhere), separated by recessed grout
// about 1.5 texels wide that is rougher, darker and noisy. Every colour is grey
// (R = G = B), so the material is grey throughout and uniform on the tile faces.
Surface buildTiles(const MaterialSpec& spec) {
  Surface s(spec.width, spec.height);
  const Noise noise(spec.seed);
  const int tx = std::max(1, int(std::lround(spec.width / 8.0)));
  const int ty = std::max(1, int(std::lround(spec.height / 8.0)));
  const int gx = cellsFor(spec.width, 1.5), gy = cellsFor(spec.height, 1.5);
  constexpr double kGroutHalf = 0.1;  // of a tile: 1.6 texels of grout at 8 texels a tile
  forEachFineSample(s, [&](std::size_t k, double u, double v) {
    const double a = u * tx - std::floor(u * tx), b = v * ty - std::floor(v * ty);
    const double edge = std::min({a, 1.0 - a, b, 1.0 - b});  // 0 on the tile border
    const double face = smoothstep(kGroutHalf * 0.6, kGroutHalf, edge);
    const double grain = noise.fbm(u, v, gx, gy, 2, 71);
    s.height[k] = float(0.6 * face + 0.1 * (1.0 - face) * grain);
    const float grey = float(0.55 * face + (0.22 + 0.1 * grain) * (1.0 - face));
    s.albedo[k] = Vec3::Constant(grey);
    s.alpha[k] = float(0.1 * face + 0.7 * (1.0 - face));
    s.f0[k] = float(0.05 * face + 0.03 * (1.0 - face));
  });
  finishSurface(s);
  return s;
}

// Lacquered studs: round domes about 6 texels apart on a jittered grid, each
// about 2.2 texels in radius and nearly as tall, on a flat, rough slate base.
// The domes are steep, so a light 45 degrees from the zenith throws a shadow
// about as long as a dome is wide (sharp, long cast shadows), and the lacquer
// (GGX roughness 0.06-0.1) gives tight, bright highlights that move over each
// dome with the light. Two lacquer colours, chosen per dome, with tone jitter.
Surface buildStuds(const MaterialSpec& spec) {
  Surface s(spec.width, spec.height);
  const Noise noise(spec.seed);
  const int cx = cellsFor(spec.width, 6.0), cy = cellsFor(spec.height, 6.0);
  const int gx = cellsFor(spec.width, 2.0), gy = cellsFor(spec.height, 2.0);
  const double cellTexels = double(spec.width) / cx;
  const Vec3 red(0.42f, 0.05f, 0.04f), amber(0.50f, 0.30f, 0.05f), slate(0.09f, 0.09f, 0.10f);
  forEachFineSample(s, [&](std::size_t k, double u, double v) {
    const double x = u * cx, y = v * cy;
    const int i = int(std::floor(x)), j = int(std::floor(y));
    const int wi = wrapIndex(i, cx), wj = wrapIndex(j, cy);
    // Centres jittered by up to 0.1 cell and radii of 0.34-0.40 cell keep every
    // dome inside its own cell.
    const double px = i + 0.5 + 0.2 * (noise.hash(81, wi, wj) - 0.5);
    const double py = j + 0.5 + 0.2 * (noise.hash(82, wi, wj) - 0.5);
    const double radius = 0.34 + 0.06 * noise.hash(83, wi, wj);
    const double r = std::hypot(x - px, y - py) / radius;
    const double dome = r < 1.0 ? std::sqrt(1.0 - r * r) : 0.0;
    const double grain = noise.fbm(u, v, gx, gy, 2, 91) - 0.5;
    s.height[k] = float(0.9 * radius * cellTexels * dome + 0.06 * grain);
    if (dome > 0.0) {
      const double tone = 0.85 + 0.3 * noise.hash(84, wi, wj);
      s.albedo[k] = (noise.hash(85, wi, wj) < 0.5 ? red : amber) * float(tone);
      s.alpha[k] = float(0.06 + 0.04 * noise.hash(86, wi, wj));
      s.f0[k] = 0.06f;
    } else {
      s.albedo[k] = slate * float(0.9 + 0.4 * grain);
      s.alpha[k] = 0.55f;
      s.f0[k] = 0.04f;
    }
  });
  finishSurface(s);
  return s;
}

// ---- Rays over the height field ----

// First hit of the view ray through (x, y) on the top plane z = hMax, going
// down along -v: the point a camera at v sees in this texel (parallax and
// masking). Steps of half a fine cell, then secant refinement.
Vec3 viewHit(const Surface& s, float x, float y, const Vec3& v) {
  const float horizontal = std::hypot(v.x(), v.y());
  if (horizontal < 1e-4f) return Vec3(x, y, heightAt(s, x, y));
  const float dt = (0.5f / kFine) / horizontal;
  const float tEnd = (s.hMax - s.hMin) / v.z() + dt;
  auto gapAt = [&](float t) {
    return s.hMax - t * v.z() - heightAt(s, x - t * v.x(), y - t * v.y());
  };
  float t0 = 0.0f, g0 = gapAt(0.0f);
  if (g0 <= 0.0f) return Vec3(x, y, heightAt(s, x, y));
  for (float t1 = dt; t1 <= tEnd + dt; t1 += dt) {
    float g1 = gapAt(t1);
    if (g1 > 0.0f) {
      t0 = t1;
      g0 = g1;
      continue;
    }
    for (int it = 0; it < 4; ++it) {
      const float tm = t0 + (t1 - t0) * g0 / (g0 - g1);
      const float gm = gapAt(tm);
      if (gm > 0.0f) {
        t0 = tm;
        g0 = gm;
      } else {
        t1 = tm;
        g1 = gm;
      }
    }
    const float t = t0 + (t1 - t0) * g0 / (g0 - g1);
    const float px = x - t * v.x(), py = y - t * v.y();
    return Vec3(px, py, heightAt(s, px, py));
  }
  const float px = x - tEnd * v.x(), py = y - tEnd * v.y();
  return Vec3(px, py, heightAt(s, px, py));
}

// Visibility of the light from surface point q: march towards l one fine cell
// at a time until the ray clears the highest point. The soft edge is the
// smallest clearance angle along the ray measured against kPenumbraTan.
float lightVisibility(const Surface& s, const Vec3& q, const Vec3& l) {
  const float horizontal = std::hypot(l.x(), l.y());
  if (horizontal < 1e-4f) return 1.0f;
  const float ds = (1.0f / kFine) / horizontal;
  const float sEnd = (s.hMax - q.z()) / l.z();
  float visibility = 1.0f;
  for (float d = ds; d <= sEnd; d += ds) {
    const float gap = q.z() + d * l.z() - heightAt(s, q.x() + d * l.x(), q.y() + d * l.y());
    visibility = std::min(visibility, 0.5f + 0.5f * gap / (d * kPenumbraTan));
    if (visibility <= 0.0f) return 0.0f;
  }
  return std::clamp(visibility, 0.0f, 1.0f);
}

// ---- Reflectance at a surface point ----

struct SurfacePoint {
  Vec3 n, albedo, sheen;
  float alpha, f0, cavity;
};

SurfacePoint pointAt(const Surface& s, float x, float y) {
  const Bilinear b = bilinear(s, x, y);
  return {blend(s.normal, b).normalized(),
          blend(s.albedo, b),
          blend(s.sheen, b),
          blend(s.alpha, b),
          blend(s.f0, b),
          blend(s.cavity, b)};
}

// Smith Lambda for GGX (Heitz 2014, Eq. 72).
float smithLambda(float cosTheta, float alpha2) {
  const float cos2 = cosTheta * cosTheta;
  const float tan2 = std::max(1.0f - cos2, 0.0f) / cos2;
  return 0.5f * (std::sqrt(1.0f + alpha2 * tan2) - 1.0f);
}

// f(l, v) * cos(theta_l) on the local frame n, without shadowing.
Vec3 reflectedCosine(const SurfacePoint& p, float sheenAlpha, const Vec3& l, const Vec3& v) {
  const float cosL = p.n.dot(l);
  // Hits on faces turned from the camera come from the bilinear surface's
  // creases; a floor of 0.02 (89 degrees) keeps 1 / cos finite there.
  const float cosV = std::max(p.n.dot(v), 0.02f);
  const Vec3 h = (l + v).normalized();
  const float cosH = std::clamp(p.n.dot(h), 0.0f, 1.0f);
  const float vDotH = std::clamp(v.dot(h), 0.0f, 1.0f);

  // GGX distribution (Walter et al. 2007, Eq. 33), height-uncorrelated Smith G.
  const float alpha2 = std::max(p.alpha * p.alpha, 1e-4f);
  const float denom = cosH * cosH * (alpha2 - 1.0f) + 1.0f;
  const float D = alpha2 / (kPi * denom * denom);
  const float G = 1.0f / (1.0f + smithLambda(cosL, alpha2) + smithLambda(cosV, alpha2));
  const float F = p.f0 + (1.0f - p.f0) * std::pow(1.0f - vDotH, 5.0f);  // Schlick 1994
  const float specular = D * G * F / (4.0f * cosL * cosV);

  // "Charlie" sheen (Estevez & Kulla 2017) with Neubelt & Pettineo's visibility.
  Vec3 sheen = Vec3::Zero();
  if (p.sheen.squaredNorm() > 0.0f) {
    const float invA = 1.0f / sheenAlpha;
    const float sin2H = std::max(1.0f - cosH * cosH, 0.0f);
    const float Ds = (2.0f + invA) * std::pow(sin2H, 0.5f * invA) / (2.0f * kPi);
    const float Vs = 1.0f / (4.0f * (cosL + cosV - cosL * cosV));
    sheen = p.sheen * (Ds * Vs);
  }
  const Vec3 diffuse = p.albedo * ((1.0f - p.f0) / kPi);
  return (diffuse + Vec3::Constant(specular) + sheen) * cosL;
}

// ---- The BTF ----

void renderTexel(const Surface& s, const std::vector<Vec3>& lights, const std::vector<Vec3>& views,
                 int x, int y, float* out) {
  // 2 x 2 stratified sub-pixel rays: a texel averages a patch of surface.
  constexpr std::array<std::array<float, 2>, 4> kSub = {
      {{0.25f, 0.25f}, {0.75f, 0.25f}, {0.25f, 0.75f}, {0.75f, 0.75f}}};
  constexpr float kSubWeight = 1.0f / kSub.size();
  const int nL = int(lights.size());
  for (int iv = 0; iv < int(views.size()); ++iv) {
    const Vec3& v = views[iv];
    if (v.z() <= 1e-3f) continue;  // below the horizon nothing is seen
    float* row = out + std::size_t(iv) * nL * 3;
    for (const auto& sub : kSub) {
      const Vec3 q = viewHit(s, x + sub[0], y + sub[1], v);
      const SurfacePoint p = pointAt(s, q.x(), q.y());
      const Vec3 ambientColour = p.albedo * (kAmbient * p.cavity / kPi);
      for (int il = 0; il < nL; ++il) {
        const Vec3& l = lights[il];
        if (l.z() <= 1e-3f) continue;  // at or below the horizon no light arrives
        Vec3 value = ambientColour * l.z();
        if (p.n.dot(l) > 0.0f) {
          const float visibility = lightVisibility(s, q, l);
          if (visibility > 0.0f) value += reflectedCosine(p, s.sheenAlpha, l, v) * visibility;
        }
        for (int c = 0; c < 3; ++c) row[il * 3 + c] += kSubWeight * value[c];
      }
    }
  }
}

std::vector<Vec3> unitVectors(const std::vector<Direction>& dirs) {
  std::vector<Vec3> out;
  out.reserve(dirs.size());
  for (const Direction& d : dirs) out.push_back(d.w.cast<float>().normalized());
  return out;
}

Btf render(const Surface& s, const MaterialSpec& spec, const Sampling& sampling) {
  Btf btf(spec.width, spec.height, sampling);
  const std::vector<Vec3> lights = unitVectors(sampling.lights());
  const std::vector<Vec3> views = unitVectors(sampling.views());
  tbb::parallel_for(tbb::blocked_range<int>(0, btf.texelCount()),
                    [&](const tbb::blocked_range<int>& r) {
                      for (int t = r.begin(); t < r.end(); ++t)
                        renderTexel(s, lights, views, t % spec.width, t / spec.width, btf.abrdf(t));
                    });
  return btf;
}

// "default" scaled by 10^e per block of texels. The exponents are spread
// evenly over [-6, 6] and shuffled, so every tile with two or more blocks
// spans the full range.
Btf buildHdr(const MaterialSpec& spec, const Sampling& sampling) {
  Btf btf = render(buildLeather(spec), spec, sampling);
  const int block = std::max(1, std::min(spec.width, spec.height) / 8);
  const int bx = (spec.width + block - 1) / block, by = (spec.height + block - 1) / block;
  const int n = bx * by;
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  // Fisher-Yates on our own hash: std::shuffle's output differs between
  // standard libraries.
  for (int i = n - 1; i > 0; --i)
    std::swap(order[i], order[int(hashUnit(spec.seed, 71, i, 0) * (i + 1))]);
  for (int t = 0; t < btf.texelCount(); ++t) {
    const int b = (t / spec.width / block) * bx + (t % spec.width) / block;
    const double e = n > 1 ? -6.0 + 12.0 * order[b] / (n - 1) : 0.0;
    const float scale = float(std::pow(10.0, e));
    float* rho = btf.abrdf(t);
    for (std::size_t i = 0; i < btf.stride(); ++i) rho[i] *= scale;
  }
  return btf;
}

}  // namespace

std::vector<std::string> materialNames() {
  return {"default", "fabric", "black", "hdr", "tiles", "studs"};
}

Btf generate(const MaterialSpec& spec, const Sampling& sampling) {
  // 8192^2 texels would already be 1.6e12 values at UBO2003 sampling; the
  // bound only rejects typos and overflow in texelCount().
  constexpr int kMaxSize = 8192;
  if (spec.width < 1 || spec.height < 1 || spec.width > kMaxSize || spec.height > kMaxSize)
    throw InputError("synthetic material: size " + std::to_string(spec.width) + "x" +
                     std::to_string(spec.height) + " is outside 1.." + std::to_string(kMaxSize));
  if (sampling.pairCount() == 0)
    throw InputError("synthetic material: the sampling has no direction pairs");

  Btf btf;
  if (spec.name == "default") {
    btf = render(buildLeather(spec), spec, sampling);
  } else if (spec.name == "fabric") {
    btf = render(buildFabric(spec), spec, sampling);
  } else if (spec.name == "black") {
    btf = Btf(spec.width, spec.height, sampling);
  } else if (spec.name == "hdr") {
    btf = buildHdr(spec, sampling);
  } else if (spec.name == "tiles") {
    btf = render(buildTiles(spec), spec, sampling);
  } else if (spec.name == "studs") {
    btf = render(buildStuds(spec), spec, sampling);
  } else {
    std::string known;
    for (const std::string& n : materialNames()) known += (known.empty() ? "" : ", ") + n;
    throw InputError("synthetic material: unknown material '" + spec.name + "' (known: " + known +
                     ")");
  }
  btf.name = "synthetic:" + spec.name;
  return btf;
}

void perturb(Btf& btf, std::uint64_t seed) {
  if (seed == 0) return;
  float* v = btf.data().data();
  const std::int64_t n = std::int64_t(btf.data().size());
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, n),
                    [&](const tbb::blocked_range<std::int64_t>& r) {
                      for (std::int64_t i = r.begin(); i < r.end(); ++i)
                        v[i] *= float(1.0 + (2.0 * hashUnit(seed, 97, i, 0) - 1.0) * 1.2e-7);
                    });
}

}  // namespace lobe::synth
