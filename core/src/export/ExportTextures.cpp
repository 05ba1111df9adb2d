// The parameter textures of an export as OpenEXR files (docs/EXPORT.md): the texture arrays
// every preset writes and the engine presets' atlases.

#include "ExportTextures.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <limits>

#include "lobe/util/Error.h"

namespace lobe::exports {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The slots of one category in storage order (layer-major, RGBA).
std::vector<int> slotsOf(const ExportModel& m, Category c) {
  std::vector<int> s;
  for (int i = 0; i < int(m.slots.size()); ++i)
    if (m.slots[std::size_t(i)].category == c) s.push_back(i);
  return s;
}

// slot -> the parameter index whose value it stores (the first one using it).
std::vector<int> slotParameter(const ExportModel& m) {
  std::vector<int> p(m.slots.size(), -1);
  for (int i = 0; i < m.layout.size(); ++i) {
    const int s = m.source[std::size_t(i)].slot;
    if (s >= 0 && p[std::size_t(s)] < 0) p[std::size_t(s)] = i;
  }
  return p;
}

// Whether the levels form a complete EXR mip chain (round-down sizes to 1 x 1).
bool completeChain(const ExportModel& m) {
  for (std::size_t i = 1; i < m.levels.size(); ++i)
    if (m.levels[i].width != std::max(1, m.levels[i - 1].width / 2) ||
        m.levels[i].height != std::max(1, m.levels[i - 1].height / 2))
      return false;
  const ExportLevel& last = m.levels.back();
  return last.width == 1 && last.height == 1;
}

std::vector<float> slotImage(const ExportModel& m, const ExportLevel& l,
                             const std::vector<int>& slots, const std::vector<int>& param,
                             int channels) {
  const int texels = l.width * l.height;
  std::vector<float> px(std::size_t(texels) * std::size_t(channels), 0.0f);
  for (int t = 0; t < texels; ++t)
    for (std::size_t c = 0; c < slots.size(); ++c)
      px[std::size_t(t) * std::size_t(channels) + c] =
          float(l.params[std::size_t(t) * std::size_t(m.layout.size()) +
                         std::size_t(param[std::size_t(slots[c])])]);
  return px;
}

}  // namespace

void writeExr(const fs::path& path, const std::vector<std::vector<float>>& levels,
              const std::vector<std::pair<int, int>>& sizes, const std::vector<std::string>& names,
              bool half, bool mipmap) {
  const auto format = half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT;
  auto out = OIIO::ImageOutput::create(path.string());
  if (!out) throw WorkError(path.string() + ": cannot write EXR (" + OIIO::geterror() + ")");
  for (std::size_t m = 0; m < levels.size(); ++m) {
    OIIO::ImageSpec spec(sizes[m].first, sizes[m].second, int(names.size()), format);
    spec.channelnames = names;
    spec.alpha_channel = -1;
    spec.attribute("compression", "zip");
    if (mipmap) {  // OpenEXR mipmaps are tiled; levels round down, like GL's chain
      spec.tile_width = spec.tile_height = 32;
      spec.attribute("textureformat", "Plain Texture");  // what makes OIIO write levels
      spec.attribute("openexr:levelmode", 1);            // MIPMAP_LEVELS
      spec.attribute("openexr:roundingmode", 0);         // ROUND_DOWN
    }
    const auto mode = m == 0 ? OIIO::ImageOutput::Create : OIIO::ImageOutput::AppendMIPLevel;
    if (!out->open(path.string(), spec, mode) ||
        !out->write_image(OIIO::TypeDesc::FLOAT, levels[m].data()))
      throw WorkError(path.string() + ": cannot write EXR (" + out->geterror() + ")");
  }
  if (!out->close())
    throw WorkError(path.string() + ": cannot write EXR (" + out->geterror() + ")");
}

json writeTextureArrays(const ExportModel& m, const fs::path& dir,
                        std::vector<std::string>& files) {
  const std::vector<int> param = slotParameter(m);
  const bool mipmap = completeChain(m);
  const bool half = m.precision == Precision::Half;
  std::error_code ec;
  fs::create_directories(dir / "textures", ec);
  if (ec) throw WorkError((dir / "textures").string() + ": cannot create (" + ec.message() + ")");
  json arrays = json::object();
  for (int c = 0; c < kCategoryCount; ++c) {
    const Category cat = Category(c);
    const std::vector<int> slots = slotsOf(m, cat);
    if (slots.empty()) continue;
    std::vector<std::string> names;
    json layers = json::array();
    for (std::size_t i = 0; i < slots.size(); ++i) {
      names.push_back(m.slots[std::size_t(slots[i])].name);
      if (i % 4 == 0) layers.push_back(json::array());
      layers.back().push_back(names.back());
    }
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    std::vector<std::vector<float>> images;
    std::vector<std::pair<int, int>> sizes;
    for (const ExportLevel& l : m.levels) {
      images.push_back(slotImage(m, l, slots, param, int(slots.size())));
      sizes.push_back({l.width, l.height});
      for (float v : images.back()) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
    }
    json fileList = json::array();
    const std::string base = std::string("textures/") + toString(cat);
    if (mipmap) {
      writeExr(dir / (base + ".exr"), images, sizes, names, half, true);
      files.push_back(base + ".exr");
      fileList.push_back(base + ".exr");
    } else {
      for (std::size_t i = 0; i < images.size(); ++i) {
        const std::string rel = base + "_mip" + std::to_string(i) + ".exr";
        writeExr(dir / rel, {images[i]}, {sizes[i]}, names, half, false);
        files.push_back(rel);
        fileList.push_back(rel);
      }
    }
    arrays[toString(cat)] = {{"files", fileList},
                             {"mip_storage", mipmap ? "exr-mipmap" : "file-per-mip"},
                             {"layers", layers},
                             {"channels", names},
                             {"value_range", {lo, hi}}};
  }
  return arrays;
}

void writeAtlases(const ExportModel& m, const fs::path& dir, const std::string& sub,
                  std::vector<std::string>& files) {
  const std::vector<int> param = slotParameter(m);
  const bool half = m.precision == Precision::Half;
  std::error_code ec;
  fs::create_directories(dir / sub, ec);
  for (int c = 0; c < kCategoryCount; ++c) {
    const std::vector<int> slots = slotsOf(m, Category(c));
    if (slots.empty()) continue;
    const int layers = int((slots.size() + 3) / 4);
    for (std::size_t mip = 0; mip < m.levels.size(); ++mip) {
      const ExportLevel& l = m.levels[mip];
      const std::vector<float> px = slotImage(m, l, slots, param, 4 * layers);
      std::vector<float> atlas(std::size_t(l.width) * std::size_t(l.height) * 4 *
                               std::size_t(layers));
      for (int layer = 0; layer < layers; ++layer)
        for (int t = 0; t < l.width * l.height; ++t)
          for (int ch = 0; ch < 4; ++ch)
            atlas[(std::size_t(layer) * std::size_t(l.width * l.height) + std::size_t(t)) * 4 +
                  std::size_t(ch)] =
                px[std::size_t(t) * std::size_t(4 * layers) + std::size_t(4 * layer + ch)];
      const std::string rel =
          sub + "/" + toString(Category(c)) + "_mip" + std::to_string(mip) + ".exr";
      writeExr(dir / rel, {atlas}, {{l.width, l.height * layers}}, {"R", "G", "B", "A"}, half,
               false);
      files.push_back(rel);
    }
  }
}

}  // namespace lobe::exports
