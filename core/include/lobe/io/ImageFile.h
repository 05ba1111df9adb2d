#pragma once
// Writing one texture-space image (W x H linear RGB floats, top row first):
// `.exr` keeps linear half floats, `.png` stores 8-bit sRGB (clamped to
// [0, 1]), `.hdr` Radiance RGBE. Used by `lobe slice` and `lobe render`.

#include <string>

namespace lobe::io {

// Atomic (temporary file, then rename). Throws InputError for an unknown
// extension, WorkError when the file cannot be written.
void writeImage(const std::string& path, int width, int height, const float* rgb);

}  // namespace lobe::io
