#include "lobe/io/ImageFile.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <vector>

#include "lobe/io/FolderLayouts.h"
#include "lobe/util/Error.h"

namespace lobe::io {

void writeImage(const std::string& path, int width, int height, const float* rgb) {
  namespace fs = std::filesystem;
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  const std::size_t n = std::size_t(width) * std::size_t(height) * 3;
  OIIO::ImageSpec spec;
  std::vector<unsigned char> bytes;
  std::vector<float> floats;
  const void* pixels = nullptr;
  if (ext == ".png") {
    spec = OIIO::ImageSpec(width, height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    bytes.resize(n);
    for (std::size_t i = 0; i < n; ++i)
      bytes[i] = (unsigned char)std::lround(linearToSrgb(rgb[i]) * 255.0f);
    pixels = bytes.data();
  } else if (ext == ".exr" || ext == ".hdr") {
    spec = OIIO::ImageSpec(width, height, 3,
                           ext == ".exr" ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
    // Half's finite range; RGBE stores anything non-negative.
    floats.assign(rgb, rgb + n);
    for (float& v : floats)
      v = ext == ".exr" ? std::clamp(v, -65504.0f, 65504.0f) : std::max(v, 0.0f);
    pixels = floats.data();
  } else {
    throw InputError(path + ": unknown image type '" + ext + "' (use .exr, .png or .hdr)");
  }
  // The temporary keeps the extension, which is how OIIO picks the format.
  const fs::path target(path);
  const std::string tmp =
      (target.parent_path() / ("." + target.stem().string() + ".tmp" + ext)).string();
  auto out = OIIO::ImageOutput::create(path);
  if (!out || !out->open(tmp, spec) ||
      !out->write_image(ext == ".png" ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT, pixels) ||
      !out->close()) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    std::string why = out ? out->geterror() : OIIO::geterror();
    why = why.substr(0, why.find('\n'));
    throw WorkError(path + ": cannot write the image" + (why.empty() ? "" : ": " + why));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw WorkError(path + ": cannot rename " + tmp + " into place: " + ec.message());
}

}  // namespace lobe::io
