// Readers for the image-folder layouts (docs/FORMATS.md, "Bonn UBO2003 (and
// ATRIUM)" and "UTIA"), the inverse of io/FolderLayouts.h:
//
//   ubo2003  DIR/tvTTT_pvPPP/NNNNN tlTTT plPPP tvTTT pvPPP.{jpg|jpeg|png}  8-bit sRGB
//   atrium   DIR/tvTTT_pvPPP/NNNNN tlTTT plPPP tvTTT pvPPP.hdr             Radiance RGBE, linear
//   utia     DIR/tvTTT_pvPPP/tlTTT_plPPP_tvTTT_pvPPP.{png|exr}            sRGB / half CIE XYZ
//
// What the reader tolerates, where docs/FORMATS.md leaves points unconfirmed:
//   - the sampling comes from the names only: lights are the distinct
//     (tl, pl), views the distinct (tv, pv), each sorted by (theta, phi); the
//     Bonn prefix and the listing order are never used;
//   - images may also lie directly in DIR (a flat folder), or both;
//   - a file whose name is outside the patterns (Thumbs.db, readme.txt, a
//     Bonn name with .exr) and a sub-folder that is not named tvTTT_pvPPP
//     are skipped with a warning; the other images must still form the full
//     nL x nV grid;
//   - an image whose own view disagrees with its view folder is an error, not
//     a warning: one of the two names is wrong and nothing says which;
//   - grey images are replicated to RGB, a fourth (alpha) channel is dropped
//     without premultiplying; EXR channels are found by name (X, Y, Z; else
//     R, G, B as linear RGB; else the first three as X, Y, Z);
//   - 16-bit PNGs decode like 8-bit ones, through the sRGB curve.
// ReadOptions only concern UBO2014 files; they still enter the signature so
// that every source hashes its options the same way.
//
// Opening lists and parses the names and reads every image header (not the
// pixels): a missing, duplicate, unreadable or odd-sized image is an error
// before any pixel is decoded. readPair checks the header again, since
// files can change after the open.

#include <OpenImageIO/imageio.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "lobe/io/BtfSource.h"
#include "lobe/io/FolderLayouts.h"
#include "lobe/util/Error.h"
#include "lobe/util/Hash.h"

namespace lobe::io {

namespace {

namespace fs = std::filesystem;

// How a file's stored values become linear RGB.
enum class Encoding { Srgb, Xyz, Linear };

struct Angles {
  int theta = 0, phi = 0;
  auto operator<=>(const Angles&) const = default;
};

struct Image {
  std::string rel;  // relative to DIR, '/'-separated, for messages and the signature
  std::string path;
  ImageName name;
  Encoding encoding = Encoding::Srgb;
  std::uint64_t size = 0;
  std::int64_t mtime = 0;
};

// The layout a parsed name belongs to, or nullptr if the extension is not one
// that layout ships.
const char* layoutOf(const ImageName& n) {
  const std::string& e = n.extension;
  if (n.style == ImageName::Style::Bonn) {
    if (e == "jpg" || e == "jpeg" || e == "png") return "ubo2003";
    if (e == "hdr") return "atrium";
    return nullptr;
  }
  if (e == "png" || e == "exr") return "utia";
  return nullptr;
}

Encoding encodingOf(const ImageName& n) {
  if (n.extension == "exr") return Encoding::Xyz;
  if (n.extension == "hdr") return Encoding::Linear;
  return Encoding::Srgb;
}

std::string threeDigits(const char* tag, int v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%s%03d", tag, v);
  return buf;
}

std::string viewFolderName(const Angles& v) {
  return threeDigits("tv", v.theta) + "_" + threeDigits("pv", v.phi);
}

// OIIO messages can span lines; ours are one line.
std::string firstLine(std::string message) {
  const std::size_t end = message.find('\n');
  if (end != std::string::npos) message.resize(end);
  if (message.empty()) message = "unknown error";
  return message;
}

std::string sizeText(int w, int h) {
  return std::to_string(w) + "x" + std::to_string(h);
}

std::unique_ptr<OIIO::ImageInput> openImage(const std::string& path) {
  OIIO::ImageSpec config;
  // Keep the colour of RGBA images as stored; the alpha channel is dropped.
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path, &config);
  if (!in) throw InputError(path + ": cannot read the image: " + firstLine(OIIO::geterror()));
  in->threads(1);  // readPair already runs on several threads
  return in;
}

// The inverse of kLinearSrgbToXyz, computed in double.
Eigen::Matrix3f xyzToLinearSrgb() {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = double(kLinearSrgbToXyz[r][c]);
  return m.inverse().cast<float>();
}

// srgbToLinear of every 8-bit code: the exact inverse of the writer's
// lround(255 linearToSrgb(v)), and 256 pow calls instead of one per value.
std::array<float, 256> srgbCodeTable() {
  std::array<float, 256> table{};
  for (int i = 0; i < 256; ++i) table[std::size_t(i)] = srgbToLinear(float(i) / 255.0f);
  return table;
}

// Which stored channels become R, G, B (equal indices replicate a grey one).
std::array<int, 3> channelMap(const OIIO::ImageSpec& spec, Encoding encoding, bool& asXyz) {
  asXyz = false;
  if (spec.nchannels < 3) return {0, 0, 0};
  if (encoding == Encoding::Xyz) {
    const int x = spec.channelindex("X"), y = spec.channelindex("Y"), z = spec.channelindex("Z");
    if (x >= 0 && y >= 0 && z >= 0) {
      asXyz = true;
      return {x, y, z};
    }
    const int r = spec.channelindex("R"), g = spec.channelindex("G"), b = spec.channelindex("B");
    if (r >= 0 && g >= 0 && b >= 0) return {r, g, b};
    asXyz = true;
  }
  return {0, 1, 2};
}

class ImageFolderSource final : public BtfSource {
 public:
  ImageFolderSource(std::string dir, std::string format, std::vector<Image> images, Sampling s,
                    std::vector<std::string> warnings, const ReadOptions& options)
      : images_(std::move(images)), options_(options) {
    path_ = std::move(dir);
    format_ = std::move(format);
    sampling_ = std::move(s);
    warnings_ = std::move(warnings);
    readHeaders();
  }

  bool pairMajor() const override { return true; }

  void readPair(int k, float* rgb) const override {
    assert(k >= 0 && k < pairCount());
    const Image& image = images_[std::size_t(k)];
    auto in = openImage(image.path);
    const OIIO::ImageSpec& spec = in->spec();
    // Checked again: a file may have changed since the folder was opened.
    checkHeader(image, spec);

    const std::size_t n = std::size_t(width_) * std::size_t(height_);
    const std::size_t nc = std::size_t(spec.nchannels);
    bool asXyz = false;
    const std::array<int, 3> map = channelMap(spec, image.encoding, asXyz);

    if (image.encoding == Encoding::Srgb && spec.format == OIIO::TypeDesc::UINT8) {
      // Raw codes, never OIIO's own colour handling, so the decoding is the
      // exact inverse of the writer's.
      std::vector<unsigned char> codes(n * nc);
      readAll(*in, image, OIIO::TypeDesc::UINT8, codes.data());
      for (std::size_t t = 0; t < n; ++t)
        for (int c = 0; c < 3; ++c) rgb[t * 3 + c] = srgbTable_[codes[t * nc + map[c]]];
      return;
    }

    std::vector<float> values(n * nc);
    readAll(*in, image, OIIO::TypeDesc::FLOAT, values.data());
    for (std::size_t t = 0; t < n; ++t) {
      const float* v = &values[t * nc];
      float* out = rgb + t * 3;
      if (asXyz) {
        const Eigen::Vector3f xyz(v[map[0]], v[map[1]], v[map[2]]);
        const Eigen::Vector3f linear = xyzToRgb_ * xyz;
        for (int c = 0; c < 3; ++c) out[c] = linear[c];
      } else if (image.encoding == Encoding::Srgb) {
        // 16-bit integer images arrive here, normalised to [0, 1].
        for (int c = 0; c < 3; ++c) out[c] = srgbToLinear(v[map[c]]);
      } else {
        for (int c = 0; c < 3; ++c) out[c] = v[map[c]];
      }
      // NaN or Inf in a measured image is rejected (docs/INPUT.md), named by file
      // and pixel here where the file is known; masking it would silently change
      // the material.
      if (!(std::isfinite(out[0]) && std::isfinite(out[1]) && std::isfinite(out[2])))
        throw InputError(
            image.path + ": non-finite value (" +
            (std::isnan(out[0]) || std::isnan(out[1]) || std::isnan(out[2]) ? "NaN" : "Inf") +
            ") at pixel (" + std::to_string(t % std::size_t(width_)) + ", " +
            std::to_string(t / std::size_t(width_)) + ")");
    }
  }

  std::uint64_t signature() const override {
    Fnv1a h;
    h.add(format_);
    // images_ is in pair order, which follows from the names; hash the names
    // sorted so that the hash depends only on the set of files.
    std::vector<const Image*> sorted;
    for (const Image& i : images_) sorted.push_back(&i);
    std::sort(sorted.begin(), sorted.end(),
              [](const Image* a, const Image* b) { return a->rel < b->rel; });
    for (const Image* i : sorted) {
      h.add(i->rel);
      h.add(i->size);
      h.add(std::uint64_t(i->mtime));
    }
    h.add(std::uint64_t(options_.flipRows));
    h.add(std::uint64_t(options_.includeCosine));
    return h.value();
  }

 private:
  void checkHeader(const Image& image, const OIIO::ImageSpec& spec) const {
    if (spec.width != width_ || spec.height != height_)
      throw InputError(image.path + ": the image is " + sizeText(spec.width, spec.height) +
                       ", but " + images_.front().rel + " is " + sizeText(width_, height_) +
                       "; every image of a folder must have the same size");
    if (spec.nchannels < 1) throw InputError(image.path + ": the image has no channels");
  }

  // The first pair's header gives the size; every other header is checked
  // too, in parallel. That costs 0.12 s for 6561 JPEGs of 256^2 on 2 cores
  // (warm cache; decoding them takes 7 s), and reports a broken or odd-sized
  // image when the folder is opened rather than minutes into a store build.
  void readHeaders() {
    const Image& first = images_.front();
    {
      auto in = openImage(first.path);
      const OIIO::ImageSpec& spec = in->spec();
      if (spec.width <= 0 || spec.height <= 0 || spec.nchannels < 1)
        throw InputError(first.path + ": the image has no pixels");
      width_ = spec.width;
      height_ = spec.height;
      bool asXyz = false;
      channelMap(spec, first.encoding, asXyz);
      if (first.encoding == Encoding::Xyz && spec.nchannels >= 3 && asXyz &&
          spec.channelindex("X") < 0)
        warnings_.push_back(first.path +
                            ": the EXR has no X, Y, Z (or R, G, B) channels; the first three "
                            "are read as CIE XYZ");
    }
    // One message per pair, so the error reported is the first in pair order
    // whatever the threads' timing.
    std::vector<std::string> errors(images_.size());
    tbb::parallel_for(std::size_t(1), images_.size(), [&](std::size_t k) {
      try {
        checkHeader(images_[k], openImage(images_[k].path)->spec());
      } catch (const InputError& e) {
        errors[k] = e.what();
      }
    });
    const auto bad = std::count_if(errors.begin(), errors.end(),
                                   [](const std::string& e) { return !e.empty(); });
    if (bad == 0) return;
    const std::string& firstError = *std::find_if(errors.begin(), errors.end(),
                                                  [](const std::string& e) { return !e.empty(); });
    throw InputError(bad == 1 ? firstError
                              : firstError + " (and " + std::to_string(bad - 1) +
                                    " more images with problems)");
  }

  static void readAll(OIIO::ImageInput& in, const Image& image, OIIO::TypeDesc type, void* out) {
    if (!in.read_image(0, 0, 0, in.spec().nchannels, type, out))
      throw InputError(image.path + ": cannot decode the image: " + firstLine(in.geterror()));
  }

  std::vector<Image> images_;  // images_[k] holds pair k
  ReadOptions options_;
  std::array<float, 256> srgbTable_ = srgbCodeTable();
  Eigen::Matrix3f xyzToRgb_ = xyzToLinearSrgb();
};

// ---- Listing ----

struct Listing {
  std::vector<Image> images;
  std::vector<std::string> skipped;  // warnings, one per skipped file or folder
  std::string firstSkipped;          // the path of the first of them
  bool viewFolders = false;          // some image lies in a tvTTT_pvPPP folder
};

void skip(Listing& out, const fs::path& p, const std::string& why) {
  if (out.skipped.empty()) out.firstSkipped = p.string();
  out.skipped.push_back(p.string() + why);
}

std::string relPath(const fs::path& p, const fs::path& root) {
  return p.lexically_relative(root).generic_string();
}

// Adds the file if its name is an image of a known layout.
void addFile(const fs::directory_entry& entry, const fs::path& root, const Angles* folderView,
             Listing& out) {
  const std::string fileName = entry.path().filename().string();
  const std::string rel = relPath(entry.path(), root);
  ImageName name;
  if (!parseImageName(fileName, name)) {
    skip(out, entry.path(), ": not a UBO2003, UTIA or ATRIUM image name, skipped");
    return;
  }
  if (!layoutOf(name)) {
    skip(out, entry.path(),
         ": ." + name.extension + " is not read for " +
             (name.style == ImageName::Style::Bonn ? "Bonn names (jpg, jpeg, png or hdr), skipped"
                                                   : "UTIA names (png or exr), skipped"));
    return;
  }
  if (folderView && (folderView->theta != name.thetaV || folderView->phi != name.phiV))
    throw InputError(entry.path().string() + ": the name says view " +
                     threeDigits("tv", name.thetaV) + " " + threeDigits("pv", name.phiV) +
                     " but the image lies in folder " + viewFolderName(*folderView) +
                     "; rename or move one of them");
  if (name.thetaL > 90 || name.thetaV > 90 || name.phiL >= 360 || name.phiV >= 360)
    throw InputError(entry.path().string() +
                     ": an angle is out of range (theta must be 0..90, phi 0..359 degrees)");

  std::error_code ec;
  Image image;
  image.rel = rel;
  image.path = entry.path().string();
  image.name = name;
  image.encoding = encodingOf(name);
  image.size = entry.file_size(ec);
  if (!ec) image.mtime = std::int64_t(entry.last_write_time(ec).time_since_epoch().count());
  if (ec) throw InputError(image.path + ": cannot read the file's size or time: " + ec.message());
  out.images.push_back(std::move(image));
  if (folderView) out.viewFolders = true;
}

Listing listFolder(const std::string& dir) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec))
    throw InputError(dir + ": not a folder" + (ec ? " (" + ec.message() + ")" : std::string()));

  // Sorted listings make warnings and messages independent of the file system's order.
  const auto sortedEntries = [](const fs::path& folder) {
    std::error_code err;
    std::vector<fs::directory_entry> entries;
    for (fs::directory_iterator it(folder, err), end; !err && it != end; it.increment(err))
      entries.push_back(*it);
    if (err) throw InputError(folder.string() + ": cannot list the folder: " + err.message());
    std::sort(entries.begin(), entries.end(),
              [](const auto& a, const auto& b) { return a.path() < b.path(); });
    return entries;
  };

  Listing out;
  for (const fs::directory_entry& entry : sortedEntries(root)) {
    std::error_code err;
    if (entry.is_directory(err)) {
      Angles view;
      if (!parseViewFolderName(entry.path().filename().string(), view.theta, view.phi)) {
        skip(out, entry.path(), ": not a view folder (tvTTT_pvPPP), skipped");
        continue;
      }
      for (const fs::directory_entry& file : sortedEntries(entry.path())) {
        if (file.is_regular_file(err))
          addFile(file, root, &view, out);
        else
          skip(out, file.path(), ": not an image file, skipped");
      }
    } else if (entry.is_regular_file(err)) {
      addFile(entry, root, nullptr, out);
    }
  }
  return out;
}

// The name a missing pair's image would have, for the error message. The Bonn
// prefix is filled in when every present image follows the writer's
// l nV + v, else left as "?????".
std::string expectedName(const Listing& listing, const Image& sample, bool prefixKnown,
                         const Angles& light, const Angles& view, int index) {
  const bool bonn = sample.name.style == ImageName::Style::Bonn;
  const char sep = bonn ? ' ' : '_';
  std::string name = threeDigits("tl", light.theta) + sep + threeDigits("pl", light.phi) + sep +
                     threeDigits("tv", view.theta) + sep + threeDigits("pv", view.phi) + "." +
                     sample.name.extension;
  if (bonn) {
    char prefix[16];
    std::snprintf(prefix, sizeof prefix, "%05d", index);
    name = (prefixKnown ? std::string(prefix) : std::string("?????")) + " " + name;
  }
  return listing.viewFolders ? viewFolderName(view) + "/" + name : name;
}

}  // namespace

std::unique_ptr<BtfSource> openImageFolder(const std::string& dir, const ReadOptions& options) {
  Listing listing = listFolder(dir);
  if (listing.images.empty())
    throw InputError(dir + ": no BTF images found (expected UBO2003, UTIA or ATRIUM names)");

  const char* format = layoutOf(listing.images.front().name);
  for (const Image& i : listing.images)
    if (std::string(layoutOf(i.name)) != format)
      throw InputError(dir + ": mixes " + format + " and " + layoutOf(i.name) + " images ('" +
                       listing.images.front().rel + "' and '" + i.rel + "')");

  std::set<Angles> lightSet, viewSet;
  for (const Image& i : listing.images) {
    lightSet.insert({i.name.thetaL, i.name.phiL});
    viewSet.insert({i.name.thetaV, i.name.phiV});
  }
  const std::vector<Angles> lights(lightSet.begin(), lightSet.end());
  const std::vector<Angles> views(viewSet.begin(), viewSet.end());
  const auto indexOf = [](const std::vector<Angles>& v, const Angles& a) {
    return int(std::lower_bound(v.begin(), v.end(), a) - v.begin());
  };
  const int nL = int(lights.size()), nV = int(views.size());

  // Images sorted by pair k = v nL + l: duplicates are neighbours and the
  // first gap is the first missing pair, without an nL x nV table (names
  // gone wrong can make nL and nV as large as the image count).
  std::vector<std::pair<std::int64_t, int>> byKey;  // (k, index into listing.images)
  bool prefixKnown = true;
  std::map<std::string, int> extensionCount;
  for (int i = 0; i < int(listing.images.size()); ++i) {
    const Image& image = listing.images[std::size_t(i)];
    const int l = indexOf(lights, {image.name.thetaL, image.name.phiL});
    const int v = indexOf(views, {image.name.thetaV, image.name.phiV});
    byKey.emplace_back(std::int64_t(v) * nL + l, i);
    prefixKnown = prefixKnown && image.name.index == l * nV + v;
    ++extensionCount[image.name.extension];
  }
  std::sort(byKey.begin(), byKey.end());
  for (std::size_t j = 1; j < byKey.size(); ++j)
    if (byKey[j].first == byKey[j - 1].first)
      throw InputError(dir + ": '" + listing.images[std::size_t(byKey[j - 1].second)].rel +
                       "' and '" + listing.images[std::size_t(byKey[j].second)].rel +
                       "' hold the same light and view; remove one of them");

  const std::int64_t pairs = std::int64_t(nL) * nV;
  const std::int64_t missing = pairs - std::int64_t(byKey.size());
  if (missing > 0) {
    std::int64_t k = 0;
    while (k < std::int64_t(byKey.size()) && byKey[std::size_t(k)].first == k) ++k;
    const int l = int(k % nL), v = int(k / nL);
    // Name the missing file as its neighbours are named: the commonest extension.
    const auto commonest =
        std::max_element(extensionCount.begin(), extensionCount.end(),
                         [](const auto& a, const auto& b) { return a.second < b.second; });
    Image sample = listing.images.front();
    sample.name.extension = commonest->first;
    std::string message =
        dir + ": " + std::to_string(missing) + " of " + std::to_string(pairs) + " images (" +
        std::to_string(nL) + " lights x " + std::to_string(nV) + " views) are missing, first '" +
        expectedName(listing, sample, prefixKnown, lights[l], views[v], l * nV + v) + "'";
    // Misspelt names are a likely cause of missing images: say what was skipped.
    const std::size_t nSkipped = listing.skipped.size();
    if (nSkipped == 1)
      message += "; skipped 1 entry with another name: '" + listing.firstSkipped + "'";
    if (nSkipped > 1)
      message += "; skipped " + std::to_string(nSkipped) + " entries with other names, first '" +
                 listing.firstSkipped + "'";
    throw InputError(message);
  }

  std::vector<Direction> lightDirs, viewDirs;
  for (const Angles& a : lights) lightDirs.push_back(Direction::fromDegrees(a.theta, a.phi));
  for (const Angles& a : views) viewDirs.push_back(Direction::fromDegrees(a.theta, a.phi));

  std::vector<Image> byPair;
  byPair.reserve(byKey.size());
  for (const auto& [k, i] : byKey) byPair.push_back(std::move(listing.images[std::size_t(i)]));

  return std::make_unique<ImageFolderSource>(dir, format, std::move(byPair),
                                             Sampling(std::move(lightDirs), std::move(viewDirs)),
                                             std::move(listing.skipped), options);
}

}  // namespace lobe::io
