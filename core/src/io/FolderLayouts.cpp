#include "lobe/io/FolderLayouts.h"

#include <OpenImageIO/imageio.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <vector>

#include "lobe/util/Error.h"

namespace lobe::io {

// IEC 61966-2-1 (sRGB), Annex F: linear sRGB with D65 white to CIE 1931 XYZ.
const float kLinearSrgbToXyz[3][3] = {{0.4124564f, 0.3575761f, 0.1804375f},
                                      {0.2126729f, 0.7151522f, 0.0721750f},
                                      {0.0193339f, 0.1191920f, 0.9503041f}};

float linearToSrgb(float linear) {
  const float c = std::clamp(linear, 0.0f, 1.0f);
  return c <= 0.0031308f ? 12.92f * c : 1.055f * std::pow(c, 1.0f / 2.4f) - 0.055f;
}

float srgbToLinear(float encoded) {
  const float c = std::clamp(encoded, 0.0f, 1.0f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

namespace {

namespace fs = std::filesystem;

// Half's largest finite value: EXR pixels are clamped to it rather than
// written as infinity.
constexpr float kHalfMax = 65504.0f;

enum class Encoding { Srgb8, XyzHalf, LinearRgbe };

struct Angles {
  int theta, phi;
  bool operator<(const Angles& o) const { return theta != o.theta ? theta < o.theta : phi < o.phi; }
};

Angles rounded(const Direction& d) {
  const int theta = int(std::lround(d.thetaDeg));
  int phi = int(std::lround(d.phiDeg)) % 360;
  if (phi < 0) phi += 360;
  return {theta, phi};
}

std::vector<Angles> roundedUnique(const std::string& dir, const std::vector<Direction>& dirs,
                                  const char* kind) {
  std::vector<Angles> out;
  std::set<Angles> seen;
  for (std::size_t i = 0; i < dirs.size(); ++i) {
    const Angles a = rounded(dirs[i]);
    if (!seen.insert(a).second)
      throw InputError(dir + ": " + kind + " " + std::to_string(i) + " (theta " +
                       std::to_string(dirs[i].thetaDeg) + ", phi " +
                       std::to_string(dirs[i].phiDeg) +
                       ") rounds to the same whole degrees as an earlier one; the folder "
                       "layouts name images by whole degrees");
    out.push_back(a);
  }
  return out;
}

std::string format(const char* pattern, int a, int b) {
  char buf[32];
  std::snprintf(buf, sizeof buf, pattern, a, b);
  return buf;
}

std::string viewFolder(const Angles& v) {
  return format("tv%03d_pv%03d", v.theta, v.phi);
}

// Ubo2003 and Atrium share the Bonn names.
bool bonnNames(FolderLayout layout) {
  return layout != FolderLayout::Utia;
}

std::string imageName(FolderLayout layout, int index, const Angles& l, const Angles& v,
                      const std::string& ext) {
  const bool bonn = bonnNames(layout);
  const std::string lightPart = format(bonn ? "tl%03d pl%03d" : "tl%03d_pl%03d", l.theta, l.phi);
  const std::string viewPart = format(bonn ? "tv%03d pv%03d" : "tv%03d_pv%03d", v.theta, v.phi);
  if (bonn) {
    char prefix[16];
    std::snprintf(prefix, sizeof prefix, "%05d", index);
    return std::string(prefix) + " " + lightPart + " " + viewPart + "." + ext;
  }
  return lightPart + "_" + viewPart + "." + ext;
}

// Normalises the extension and checks it against the layout.
std::string checkedExtension(const std::string& dir, FolderLayout layout, std::string ext) {
  if (!ext.empty() && ext.front() == '.') ext.erase(0, 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == "jpeg") ext = "jpg";
  switch (layout) {
    case FolderLayout::Ubo2003:
      if (ext == "jpg" || ext == "png") return ext;
      throw InputError(dir + ": extension '" + ext +
                       "' is not written for the UBO2003 layout (use jpg or png)");
    case FolderLayout::Utia:
      if (ext == "png" || ext == "exr") return ext;
      throw InputError(dir + ": extension '" + ext +
                       "' is not written for the UTIA layout (use png or exr)");
    case FolderLayout::Atrium:
      if (ext == "hdr") return ext;
      throw InputError(dir + ": extension '" + ext +
                       "' is not written for the ATRIUM layout (use hdr)");
  }
  throw InputError(dir + ": unknown folder layout");
}

void writeImage(const std::string& path, const Btf& btf, int k, Encoding encoding, bool jpeg) {
  const int w = btf.width(), h = btf.height();
  const std::size_t n = std::size_t(btf.texelCount());
  auto out = OIIO::ImageOutput::create(path);
  if (!out) throw WorkError(path + ": no image writer: " + OIIO::geterror());
  out->threads(1);  // images are written in parallel already

  if (encoding == Encoding::Srgb8) {
    std::vector<unsigned char> pixels(n * 3);
    for (std::size_t t = 0; t < n; ++t)
      for (int c = 0; c < 3; ++c)
        pixels[t * 3 + c] = (unsigned char)std::lround(255.0f * linearToSrgb(btf.at(int(t), k, c)));
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    // JPEG quality 95 keeps the compression error near the 8-bit rounding.
    if (jpeg) spec.attribute("Compression", "jpeg:95");
    if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, pixels.data()) ||
        !out->close())
      throw WorkError(path + ": " + out->geterror());
    return;
  }

  if (encoding == Encoding::LinearRgbe) {
    std::vector<float> pixels(n * 3);
    // RGBE has no sign bit: negative values (dark-frame subtraction or a
    // filter can make them) are written as 0 rather than as garbage.
    for (std::size_t t = 0; t < n; ++t)
      for (int c = 0; c < 3; ++c) pixels[t * 3 + c] = std::max(btf.at(int(t), k, c), 0.0f);
    OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::FLOAT);
    if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) ||
        !out->close())
      throw WorkError(path + ": " + out->geterror());
    return;
  }

  std::vector<float> pixels(n * 3);
  for (std::size_t t = 0; t < n; ++t) {
    const float* rgb = btf.abrdf(int(t)) + std::size_t(k) * Btf::kChannels;
    for (int r = 0; r < 3; ++r) {
      const float v = kLinearSrgbToXyz[r][0] * rgb[0] + kLinearSrgbToXyz[r][1] * rgb[1] +
                      kLinearSrgbToXyz[r][2] * rgb[2];
      pixels[t * 3 + r] = std::clamp(v, -kHalfMax, kHalfMax);
    }
  }
  OIIO::ImageSpec spec(w, h, 3, OIIO::TypeDesc::HALF);
  spec.channelnames = {"X", "Y", "Z"};
  spec.attribute("compression", "zip");
  if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) ||
      !out->close())
    throw WorkError(path + ": " + out->geterror());
}

}  // namespace

void writeFolder(const std::string& dir, const Btf& btf, FolderLayout layout,
                 const std::string& extension) {
  const std::string ext = checkedExtension(dir, layout, extension);
  if (btf.texelCount() <= 0 || btf.pairCount() <= 0)
    throw InputError(dir + ": cannot write an empty BTF");
  const Sampling& s = btf.sampling();
  const std::vector<Angles> lights = roundedUnique(dir, s.lights(), "light");
  const std::vector<Angles> views = roundedUnique(dir, s.views(), "view");
  const Encoding encoding = ext == "exr"   ? Encoding::XyzHalf
                            : ext == "hdr" ? Encoding::LinearRgbe
                                           : Encoding::Srgb8;

  for (const Angles& v : views) {
    std::error_code ec;
    const fs::path folder = fs::path(dir) / viewFolder(v);
    fs::create_directories(folder, ec);
    if (ec) throw WorkError(folder.string() + ": cannot create the folder: " + ec.message());
  }

  const int nL = s.lightCount(), nV = s.viewCount();
  tbb::parallel_for(0, btf.pairCount(), [&](int k) {
    const int l = k % nL, v = k / nL;
    const fs::path path = fs::path(dir) / viewFolder(views[v]) /
                          imageName(layout, l * nV + v, lights[l], views[v], ext);
    writeImage(path.string(), btf, k, encoding, ext == "jpg");
  });
}

}  // namespace lobe::io
