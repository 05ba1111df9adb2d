// The metallic-roughness fallback of an export (PbrFallback.h): a per-texel search
// over roughness, metallic and the normal, with the base colour solved per channel
// for each candidate, then measured as the 8-bit textures store it.

#include "lobe/export/PbrFallback.h"

#include <OpenImageIO/imageio.h>
#include <tbb/parallel_for.h>

#include <array>
#include <cmath>
#include <limits>

#include "ExportModelMath.h"
#include "lobe/util/Error.h"

namespace lobe::exports {

using FitPairs = PbrSearchPairs::Pairs;

namespace {

constexpr double kPi = 3.14159265358979323846;
// glTF's dielectric F0 (Appendix B: "0.04, an index of refraction of 1.5").
constexpr double kDielectricF0 = 0.04;

// The terms of Appendix B's BRDF at one pair that do not depend on the base colour:
// f_c = b (1 - A - m (1 - s) b) (1 - m) / pi + (A + m (1 - s) b) DV, rho = f NL, with
// s = (1 - |V.H|)^5 and A = s + 0.04 (1 - m)(1 - s) (F = A + m (1 - s) b).
struct PairTerms {
  double nl = 0.0, s = 0.0, dv = 0.0;
};

PairTerms pairTerms(const Vector3d& n, double roughness, const Vector3d& l, const Vector3d& v) {
  PairTerms t;
  const double nl = n.dot(l), nv = n.dot(v);
  if (nl <= 0.0 || nv <= 0.0) return t;  // Heaviside terms of Appendix B
  const Vector3d h = (l + v).normalized();
  const double nh = std::max(n.dot(h), 0.0), vh = std::abs(v.dot(h));
  const double a = roughness * roughness, a2 = a * a;
  const double den = nh * nh * (a2 - 1.0) + 1.0;
  const double d = a2 / (kPi * den * den);
  const double vis = 1.0 / ((nl + std::sqrt(a2 + (1.0 - a2) * nl * nl)) *
                            (nv + std::sqrt(a2 + (1.0 - a2) * nv * nv)));
  t.nl = nl;
  const double u = 1.0 - vh, u2 = u * u;
  t.s = u2 * u2 * u;
  t.dv = d * vis;
  return t;
}

// rho_c = (q b^2 + a b + c) of one pair and channel, for metallic m.
void coefficients(const PairTerms& t, double m, double& q, double& a, double& c) {
  const double A = t.s + kDielectricF0 * (1.0 - m) * (1.0 - t.s);
  q = -m * (1.0 - m) * (1.0 - t.s) / kPi * t.nl;
  a = ((1.0 - A) * (1.0 - m) / kPi + m * (1.0 - t.s) * t.dv) * t.nl;
  c = A * t.dv * t.nl;
}

// One candidate (normal, roughness, metallic) of one texel: the base colour solved
// per channel (Newton on the quartic in b, from the linear solution; in [0, 1]) and
// the weighted squared error. terms[i] are pairTerms for the candidate's normal and
// roughness at the fit pairs, y the target (K x 3).
double solveBase(const std::vector<PairTerms>& terms, const FitPairs& P, const MatrixXd& y,
                 double m, double base[3]) {
  double err = 0.0;
  const std::size_t n = terms.size();
  std::vector<double> q(n), a(n), c(n);
  for (std::size_t i = 0; i < n; ++i) coefficients(terms[i], m, q[i], a[i], c[i]);
  for (int ch = 0; ch < 3; ++ch) {
    double saa = 0.0, say = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = y(P.k[i], ch) - c[i];
      saa += P.w[i] * a[i] * a[i];
      say += P.w[i] * a[i] * r;
    }
    double b = saa > 0.0 ? std::clamp(say / saa, 0.0, 1.0) : 0.5;
    for (int it = 0; it < 4 && m > 0.0 && m < 1.0; ++it) {
      double g = 0.0, h = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double r = q[i] * b * b + a[i] * b + c[i] - y(P.k[i], ch);
        const double dr = 2.0 * q[i] * b + a[i];
        g += P.w[i] * r * dr;
        h += P.w[i] * (dr * dr + r * 2.0 * q[i]);
      }
      if (h <= 0.0) break;
      b = std::clamp(b - g / h, 0.0, 1.0);
    }
    base[ch] = b;
    for (std::size_t i = 0; i < n; ++i) {
      const double r = q[i] * b * b + a[i] * b + c[i] - y(P.k[i], ch);
      err += P.w[i] * r * r;
    }
  }
  return err;
}

struct Candidate {
  Vector3d normal = Vector3d::UnitZ();
  double roughness = 0.5, metallic = 0.0, base[3] = {0.5, 0.5, 0.5};
  double err = std::numeric_limits<double>::infinity();
};

std::vector<PairTerms> termsOf(const FitPairs& P, const Vector3d& n, double roughness) {
  std::vector<PairTerms> t(P.l.size());
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = pairTerms(n, roughness, P.l[i], P.v[i]);
  return t;
}

// The best roughness and metallic on the grids for normal n.
void searchRoughnessMetallic(const FitPairs& P, const MatrixXd& y, const Vector3d& n,
                             Candidate& best) {
  for (int r = 1; r <= 20; ++r) {
    const double roughness = 0.05 * r;
    const std::vector<PairTerms> t = termsOf(P, n, roughness);
    for (double m : {0.0, 0.25, 0.5, 0.75, 1.0}) {
      Candidate c;
      c.normal = n;
      c.roughness = roughness;
      c.metallic = m;
      c.err = solveBase(t, P, y, m, c.base);
      if (c.err < best.err) best = c;
    }
  }
}

// Normals on two rings (step and twice it) of 8 azimuths around the best so far, for
// each step in turn.
void searchNormal(const FitPairs& P, const MatrixXd& y, std::initializer_list<double> steps,
                  Candidate& best) {
  for (double step : steps) {
    const Vector3d centre = best.normal;
    const Vector3d t1 = centre.unitOrthogonal(), t2 = centre.cross(t1);
    for (int ring = 1; ring <= 2; ++ring)
      for (int k = 0; k < 8; ++k) {
        const double theta = ring * step * kPi / 180.0, phi = k * kPi / 4.0;
        Vector3d n =
            std::cos(theta) * centre + std::sin(theta) * (std::cos(phi) * t1 + std::sin(phi) * t2);
        if (n.z() < 0.5) continue;  // beyond 60 degrees: no normal map means that
        Candidate c = best;
        c.normal = n.normalized();
        c.err = solveBase(termsOf(P, c.normal, c.roughness), P, y, c.metallic, c.base);
        if (c.err < best.err) best = c;
      }
  }
}

double srgbToLinear(double s) {
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}
double linearToSrgb(double x) {
  return x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
}
double toByte(double x) {
  return std::round(std::clamp(x, 0.0, 1.0) * 255.0);
}

// The texel as the 8-bit textures hold it (what a viewer renders).
PbrTexel quantised(const Candidate& c) {
  PbrTexel p;
  for (int ch = 0; ch < 3; ++ch)
    p.baseColour[ch] = float(srgbToLinear(toByte(linearToSrgb(c.base[ch])) / 255.0));
  p.metallic = float(toByte(c.metallic) / 255.0);
  p.roughness = float(toByte(c.roughness) / 255.0);
  Vector3d n;
  for (int i = 0; i < 3; ++i) n[i] = toByte(0.5 * c.normal[i] + 0.5) / 255.0 * 2.0 - 1.0;
  n.normalize();
  for (int i = 0; i < 3; ++i) p.normal[i] = float(n[i]);
  return p;
}

}  // namespace

void pbrReflectance(const PbrTexel& p, const Vector3d& l, const Vector3d& v, double rgb[3]) {
  const Vector3d n(p.normal[0], p.normal[1], p.normal[2]);
  const PairTerms t = pairTerms(n, p.roughness, l, v);
  for (int ch = 0; ch < 3; ++ch) {
    double q, a, c;
    coefficients(t, p.metallic, q, a, c);
    const double b = p.baseColour[ch];
    rgb[ch] = q * b * b + a * b + c;
  }
}

// About 800 pairs for the search, every pair for its last step: a GGX lobe sharper
// than the sampling fits the subset and spikes between its pairs.
PbrSearchPairs::PbrSearchPairs(const Sampling& S) {
  const int stride = std::max(1, S.pairCount() / 800);
  for (int k = 0; k < S.pairCount(); ++k)
    for (FitPairs* P : {&subset, &all}) {
      if (P == &subset && k % stride != 0) continue;
      P->l.push_back(S.light(k).w);
      P->v.push_back(S.view(k).w);
      P->w.push_back(S.weight(k));
      P->k.push_back(k);
    }
}

PbrTexel fitPbrTexel(const PbrSearchPairs& pairs, const Eigen::MatrixXd& y) {
  Candidate best;
  // Roughness and metallic, then the normal at them, alternated once more on finer
  // rings: the normal and the lobe's width trade off against each other.
  searchRoughnessMetallic(pairs.subset, y, Vector3d::UnitZ(), best);
  searchNormal(pairs.subset, y, {12.0, 4.0}, best);
  searchRoughnessMetallic(pairs.subset, y, best.normal, best);
  searchNormal(pairs.subset, y, {2.0, 1.0}, best);
  best.err = std::numeric_limits<double>::infinity();  // compared on every pair now
  searchRoughnessMetallic(pairs.all, y, best.normal, best);
  return quantised(best);
}

PbrFallback fitPbrFallback(const ExportModel& full, const RefitTargets& targets) {
  const ExportLevel& level = full.levels.front();
  const Sampling& S = targets.sampling;
  const bool withInput = !targets.input.empty();
  const PbrSearchPairs pairs(S);
  PbrFallback f;
  f.width = level.width;
  f.height = level.height;
  f.reference = withInput ? "input" : "model";
  const int texels = level.width * level.height;
  f.texels.resize(std::size_t(texels));
  std::vector<std::array<double, 2>> sums(static_cast<std::size_t>(texels));
  tbb::parallel_for(0, texels, [&](int t) {
    const MatrixXd y =
        withInput
            ? inputTexel(*targets.input.front(), t)
            : rhoHat(full.layout, level.params.data() + std::size_t(t) * full.layout.size(), S);
    const PbrTexel p = fitPbrTexel(pairs, y);
    f.texels[std::size_t(t)] = p;
    double err = 0.0, ref = 0.0;
    for (int k = 0; k < S.pairCount(); ++k) {
      double rgb[3];
      pbrReflectance(p, S.light(k).w, S.view(k).w, rgb);
      for (int ch = 0; ch < 3; ++ch) {
        const double r = rgb[ch] - y(k, ch);
        err += S.weight(k) * r * r;
        ref += S.weight(k) * y(k, ch) * y(k, ch);
      }
    }
    sums[std::size_t(t)] = {err, ref};
  });
  double err = 0.0, ref = 0.0;
  for (const auto& s : sums) err += s[0], ref += s[1];  // fixed order: deterministic
  f.seRatioPercent = percent(err, ref);
  return f;
}

std::vector<float> fallbackSlice(const PbrFallback& f, const Vector3d& l, const Vector3d& v) {
  std::vector<float> rgb(f.texels.size() * 3);
  for (std::size_t t = 0; t < f.texels.size(); ++t) {
    double c[3];
    pbrReflectance(f.texels[t], l, v, c);
    for (int ch = 0; ch < 3; ++ch) rgb[t * 3 + std::size_t(ch)] = float(c[ch]);
  }
  return rgb;
}

std::vector<std::string> writePbrTextures(const PbrFallback& f, const std::filesystem::path& dir,
                                          std::vector<std::string>& files) {
  const std::vector<std::string> names = {"textures/fallback_base_colour.png",
                                          "textures/fallback_metallic_roughness.png",
                                          "textures/fallback_normal.png"};
  const std::size_t texels = f.texels.size();
  std::vector<std::vector<unsigned char>> images(3, std::vector<unsigned char>(texels * 3));
  for (std::size_t t = 0; t < texels; ++t) {
    const PbrTexel& p = f.texels[t];
    for (int ch = 0; ch < 3; ++ch) {
      images[0][t * 3 + std::size_t(ch)] = (unsigned char)toByte(linearToSrgb(p.baseColour[ch]));
      images[2][t * 3 + std::size_t(ch)] = (unsigned char)toByte(0.5 * p.normal[ch] + 0.5);
    }
    images[1][t * 3 + 0] = 255;  // glTF's occlusion channel (R) is not read here: white
    images[1][t * 3 + 1] = (unsigned char)toByte(p.roughness);
    images[1][t * 3 + 2] = (unsigned char)toByte(p.metallic);
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string path = (dir / names[i]).string();
    auto out = OIIO::ImageOutput::create(path);
    const OIIO::ImageSpec spec(f.width, f.height, 3, OIIO::TypeDesc::UINT8);
    if (!out || !out->open(path, spec) ||
        !out->write_image(OIIO::TypeDesc::UINT8, images[i].data()) || !out->close())
      throw WorkError(path + ": cannot write PNG");
    files.push_back(names[i]);
  }
  return names;
}

}  // namespace lobe::exports
