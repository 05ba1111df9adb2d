// libFuzzer target: the image-name and view-folder parsers of the folder
// layouts. They return false for names outside the patterns and must never
// throw or read outside the given bytes (embedded NULs included).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "lobe/io/BtfSource.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // A copy of exactly `size` bytes, so ASan flags any read past the name.
  const std::string_view name(reinterpret_cast<const char*>(data), size);
  lobe::io::ImageName parsed;
  if (lobe::io::parseImageName(name, parsed)) {
    // Whatever parses must hold what the patterns allow.
    if (parsed.thetaL < 0 || parsed.phiL < 0 || parsed.thetaV < 0 || parsed.phiV < 0) std::abort();
  }
  int thetaV = -1, phiV = -1;
  if (lobe::io::parseViewFolderName(name, thetaV, phiV) && (thetaV < 0 || phiV < 0)) std::abort();
  return 0;
}
