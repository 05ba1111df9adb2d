#include "lobe/export/ExportImporter.h"

#include <OpenImageIO/imageio.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "lobe/util/Error.h"

namespace lobe::exports {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Image {
  int width = 0, height = 0;
  std::map<std::string, int> channel;  // name -> index
  std::vector<float> px;
};

Image readLevel(const fs::path& path, int miplevel) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) throw InputError(path.string() + ": cannot read (" + OIIO::geterror() + ")");
  if (!in->seek_subimage(0, miplevel))
    throw InputError(path.string() + ": has no mip level " + std::to_string(miplevel));
  const OIIO::ImageSpec& spec = in->spec();
  Image im;
  im.width = spec.width;
  im.height = spec.height;
  for (int c = 0; c < spec.nchannels; ++c) im.channel[spec.channelnames[std::size_t(c)]] = c;
  im.px.resize(std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(spec.nchannels));
  if (!in->read_image(0, miplevel, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, im.px.data()))
    throw InputError(path.string() + ": cannot read (" + in->geterror() + ")");
  return im;
}

}  // namespace

ImportedExport importExport(const std::string& dirName) {
  const fs::path dir = dirName;
  const fs::path manifestPath = dir / "manifest.json";
  std::ifstream in(manifestPath);
  if (!in) throw InputError(manifestPath.string() + ": cannot open");
  ImportedExport out;
  try {
    out.manifest = json::parse(in);
    const json& m = out.manifest;
    out.layout = {m.at("lobes").get<int>(), m.at("variates").get<int>()};
    const json& mips = m.at("mips");
    if (mips.empty()) throw InputError(manifestPath.string() + ": mips: empty");
    out.firstMip = mips[0].at("project_mip").get<int>();
    const json& params = m.at("parameters");
    if (int(params.size()) != out.layout.size())
      throw InputError(manifestPath.string() + ": parameters: " + std::to_string(params.size()) +
                       " entries, the layout has " + std::to_string(out.layout.size()));
    for (std::size_t mip = 0; mip < mips.size(); ++mip) {
      ExportLevel level;
      level.width = mips[mip].at("width").get<int>();
      level.height = mips[mip].at("height").get<int>();
      level.pyramidLevel = mips[mip].at("pyramid_level").get<int>();
      const int texels = level.width * level.height;
      level.params.assign(std::size_t(texels) * std::size_t(out.layout.size()), 0.0);
      std::map<std::string, Image> images;  // per category
      for (const auto& [category, a] : m.at("textures").items()) {
        const bool mipmap = a.at("mip_storage").get<std::string>() == "exr-mipmap";
        const json& files = a.at("files");
        const fs::path file = dir / files.at(mipmap ? 0 : mip).get<std::string>();
        Image im = readLevel(file, mipmap ? int(mip) : 0);
        if (im.width != level.width || im.height != level.height)
          throw InputError(file.string() + ": mip " + std::to_string(mip) + " is " +
                           std::to_string(im.width) + "x" + std::to_string(im.height) +
                           ", the manifest says " + std::to_string(level.width) + "x" +
                           std::to_string(level.height));
        images[category] = std::move(im);
      }
      for (int i = 0; i < out.layout.size(); ++i) {
        const json& p = params[std::size_t(i)];
        if (p.contains("constant")) {
          const double v = p["constant"].get<double>();
          for (int t = 0; t < texels; ++t)
            level.params[std::size_t(t) * std::size_t(out.layout.size()) + std::size_t(i)] = v;
          continue;
        }
        const std::string category = p.at("texture").get<std::string>();
        const std::string name = p.at("stored_as").get<std::string>();
        const auto im = images.find(category);
        if (im == images.end())
          throw InputError(manifestPath.string() + ": parameters: " + name + " names texture '" +
                           category + "', which is not listed");
        const auto ch = im->second.channel.find(name);
        if (ch == im->second.channel.end())
          throw InputError(manifestPath.string() + ": parameters: channel " + name +
                           " is missing from the " + category + " file");
        const std::size_t nch = im->second.channel.size();
        for (int t = 0; t < texels; ++t)
          level.params[std::size_t(t) * std::size_t(out.layout.size()) + std::size_t(i)] =
              double(im->second.px[std::size_t(t) * nch + std::size_t(ch->second)]);
      }
      out.levels.push_back(std::move(level));
    }
    // Section 6.3's coordinate map S, mip 0 (the coarser mips follow from it:
    // synth::coordinateMips).
    const json& synthesis = m.value("texture_synthesis", json::object());
    if (synthesis.value("requested", false) && synthesis.value("implemented", false)) {
      const Image im = readLevel(dir / synthesis.at("file").get<std::string>(), 0);
      synth::CoordinateMap map;
      map.width = im.width;
      map.height = im.height;
      map.sampleWidth = synthesis.at("sample_width").get<int>();
      map.sampleHeight = synthesis.at("sample_height").get<int>();
      map.periodic = synthesis.value("periodic", true);
      const std::size_t nch = im.channel.size();
      for (std::size_t t = 0; t < std::size_t(im.width) * std::size_t(im.height); ++t)
        for (const char* name : {"S.x", "S.y"}) {
          const auto ch = im.channel.find(name);
          if (ch == im.channel.end())
            throw InputError(synthesis.at("file").get<std::string>() + ": no channel " + name);
          const float v = im.px[t * nch + std::size_t(ch->second)];
          const int limit = name[2] == 'x' ? map.sampleWidth : map.sampleHeight;
          if (!(v >= 0.0f && v < float(limit)))
            throw InputError(synthesis.at("file").get<std::string>() + ": " + name +
                             " outside the sample");
          map.xy.push_back(std::uint16_t(v));
        }
      out.synthesis = std::move(map);
    }
  } catch (const json::exception& e) {
    throw InputError(manifestPath.string() + ": " + e.what());
  }
  return out;
}

}  // namespace lobe::exports
