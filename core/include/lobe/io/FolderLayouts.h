#pragma once
// Writers for the image-folder layouts that measured BTFs ship in
// (docs/FORMATS.md): one image per (light, view) pair, W x H pixels, pixel (x, y)
// = texel y W + x, top row first. Used by `lobe sample` and to make test
// folders for the readers.
//
//   Ubo2003: DIR/tvTTT_pvPPP/NNNNN tlTTT plPPP tvTTT pvPPP.{jpg|png}
//            8-bit sRGB. NNNNN = l nV + v, the capture index with the view
//            fastest, which matches the one published example
//            ("tv030_pv030/00008 tl000 pl000 tv030 pv030.jpg"); readers must
//            not rely on it (docs/FORMATS.md).
//   Utia:    DIR/tvTTT_pvPPP/tlTTT_plPPP_tvTTT_pvPPP.{png|exr}
//            png: 8-bit sRGB; exr: half-float CIE XYZ (D65 white), channels
//            named X, Y, Z, values unclipped.
//   Atrium:  DIR/tvTTT_pvPPP/NNNNN tlTTT plPPP tvTTT pvPPP.hdr
//            the Bonn names and prefix of Ubo2003, as Radiance RGBE images of
//            linear RGB (docs/FORMATS.md: ATRIUM uses the Bonn names for
//            Radiance .hdr images). RGBE keeps about 8 bits of mantissa per
//            pixel, shared by the three channels, and cannot hold negative
//            values, which are written as 0.
//
// Angles are rounded to whole degrees, three digits, zero padded; phi is
// wrapped into [0, 360). Exposure: values are written as they are, so 1.0
// is 8-bit white; 8-bit images clamp to [0, 1] before the sRGB encoding (IEC
// 61966-2-1), which clips highlights above 1 as a camera would. EXR keeps
// HDR values up to half's limit of 65504 (larger ones are clamped to it).

#include <string>

#include "lobe/btf/Btf.h"

namespace lobe::io {

enum class FolderLayout { Ubo2003, Utia, Atrium };

// `extension` without or with a dot, any case: "jpg"/"png" for Ubo2003,
// "png"/"exr" for Utia, "hdr" for Atrium. Creates `dir` and the view
// folders as needed and overwrites existing images. Throws lobe::InputError
// for a bad extension or when two directions round to the same name,
// lobe::WorkError when an image cannot be written.
void writeFolder(const std::string& dir, const lobe::Btf& btf, FolderLayout layout,
                 const std::string& extension);

// The linear sRGB (D65) -> CIE XYZ matrix used for EXR, row major
// (IEC 61966-2-1), and the 8-bit transfer function, for readers and tests.
extern const float kLinearSrgbToXyz[3][3];
float linearToSrgb(float linear);
float srgbToLinear(float encoded);

}  // namespace lobe::io
