// Image and view-folder names of the UBO2003, ATRIUM and UTIA layouts
// (docs/FORMATS.md). Only the standard library is used: this file is also built
// into a libFuzzer target, so every byte string, embedded NULs included, must
// come back as true or false without exceptions or out-of-range reads.
//
// The parser checks the syntax only (fixed-width digits, exact separators, an
// alphanumeric extension); what the angles mean, and whether the extension is
// one the reader decodes, is decided by the folder reader.
#include <string_view>

#include "lobe/io/BtfSource.h"

namespace lobe::io {

namespace {

// A cursor over the name; every read checks the remaining length first.
struct Scanner {
  std::string_view s;

  bool literal(std::string_view prefix) {
    if (s.substr(0, prefix.size()) != prefix) return false;
    s.remove_prefix(prefix.size());
    return true;
  }

  // Exactly `count` decimal digits (at most 5, so the value fits an int).
  bool digits(int count, int& value) {
    if (s.size() < std::size_t(count)) return false;
    int v = 0;
    for (int i = 0; i < count; ++i) {
      const char c = s[std::size_t(i)];
      if (c < '0' || c > '9') return false;
      v = v * 10 + (c - '0');
    }
    s.remove_prefix(std::size_t(count));
    value = v;
    return true;
  }

  // "tag" followed by three digits, as in "tl075".
  bool angle(std::string_view tag, int& value) { return literal(tag) && digits(3, value); }
};

bool isAlnum(char c) {
  return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

// ".ext" up to the end of the name: one to eight ASCII letters or digits, so
// "x.jpg.bak", "x.jpg~" and "x." are rejected.
bool extension(Scanner& in, std::string& out) {
  if (!in.literal(".")) return false;
  constexpr std::size_t kMaxExtension = 8;
  if (in.s.empty() || in.s.size() > kMaxExtension) return false;
  std::string ext;
  for (const char c : in.s) {
    if (!isAlnum(c)) return false;
    ext += (c >= 'A' && c <= 'Z') ? char(c - 'A' + 'a') : c;
  }
  out = ext;
  return true;
}

// "tlTTT?plPPP?tvTTT?pvPPP" with `sep` between the fields.
bool fourAngles(Scanner& in, char sep, ImageName& name) {
  const std::string_view sepView(&sep, 1);
  return in.angle("tl", name.thetaL) && in.literal(sepView) && in.angle("pl", name.phiL) &&
         in.literal(sepView) && in.angle("tv", name.thetaV) && in.literal(sepView) &&
         in.angle("pv", name.phiV);
}

}  // namespace

bool parseImageName(std::string_view fileName, ImageName& out) {
  ImageName name;
  Scanner in{fileName};
  if (!fileName.empty() && fileName.front() == 't') {
    name.style = ImageName::Style::Utia;
    if (!fourAngles(in, '_', name)) return false;
  } else {
    name.style = ImageName::Style::Bonn;
    if (!in.digits(5, name.index) || !in.literal(" ") || !fourAngles(in, ' ', name)) return false;
  }
  if (!extension(in, name.extension)) return false;
  out = name;
  return true;
}

bool parseViewFolderName(std::string_view folderName, int& thetaV, int& phiV) {
  Scanner in{folderName};
  int theta = 0, phi = 0;
  if (!in.angle("tv", theta) || !in.literal("_") || !in.angle("pv", phi) || !in.s.empty())
    return false;
  thetaV = theta;
  phiV = phi;
  return true;
}

}  // namespace lobe::io
