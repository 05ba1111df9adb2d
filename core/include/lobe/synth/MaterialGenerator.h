#pragma once
// Synthetic BTFs that behave like measured ones: the embedded default sample,
// test data and `lobe sample`. The materials are not built to suit the SRBF
// model; they carry what real captures carry (docs/MODEL.md, "Data"): a height
// field with cast shadows, parallax and masking, spatially varying albedo and
// roughness, a glossy microfacet lobe, the cosine factor and a little
// interreflected light.
//
// Model, per texel x and pair (l, v), in texel units (one texel = 1 unit):
//   1. The view ray through the texel centre of the reference plane (the top
//      of the height field) is marched down the tiled height field; its first
//      hit q is the point seen. So texels shift with the view and occluded
//      points show their neighbours (parallax and masking).
//   2. q's normal n comes from the height gradient; its albedo, roughness and
//      Fresnel come from maps at q.
//   3. A second ray is marched from q towards l over the wrapped height field;
//      its visibility is softened over a few degrees (the light's and the
//      pixel's footprint), giving cast shadows.
//   4. B = (f_d + f_s + f_sheen) * max(0, n.l) * visibility + ambient, where
//      f_d is Lambert, f_s is GGX with Smith masking (Walter et al. 2007) and
//      Schlick Fresnel (Schlick 1994), f_sheen is the "Charlie" sheen of
//      Estevez & Kulla 2017, and the ambient term is a small cavity-weighted
//      fraction of the macro-surface irradiance cos(theta_l).
//   Each texel averages 2 x 2 sub-pixel rays. Values are linear radiance under
//   unit irradiance (perpendicular to the light), finite and >= 0.
//
// Everything is a pure function of (spec, sampling): the noise is hashed from
// the seed, so results are identical across runs and thread counts.

#include <cstdint>
#include <string>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/btf/Sampling.h"

namespace lobe::synth {

// The generator's version: part of a generated input's signature (io::openInput),
// so the texel store cache of a sample is rebuilt when its output changes.
// Bump it with any change to what generate() returns.
inline constexpr int kGeneratorVersion = 1;

struct MaterialSpec {
  std::string name = "default";  // material preset; see materialNames()
  int width = 32, height = 32;
  std::uint64_t seed = 1;
};

// The presets, in a stable order:
//   "default": brown pebble-grain leather: Worley-cell bumps with creases,
//              two-tone albedo regions, matte creases, glossy GGX tops.
//   "fabric":  a plain weave of indigo warp and ecru weft threads, mostly
//              diffuse with a sheen lobe and a weak broad specular.
//   "black":   all zeros (stability tests).
//   "hdr":     "default" scaled by 10^e per block of texels, e spread over
//              [-6, 6], so values span about 1e-9 .. 1e6 (stability tests).
//   "tiles":   grey glazed tiles: flat uniform tile faces, recessed rough noisy
//              grout; grey everywhere (export tests and benchmarks).
//   "studs":   glossy lacquered domes, steep enough for long, sharp cast
//              shadows, with tight highlights, on a rough slate base.
std::vector<std::string> materialNames();

// Throws lobe::InputError for an unknown name, a size outside 1..8192 or an
// empty sampling.
lobe::Btf generate(const MaterialSpec& spec,
                   const lobe::Sampling& sampling = lobe::Sampling::ubo2003());

// Multiplies every value by 1 + u * 1.2e-7, u uniform in [-1, 1) and hashed
// from (seed, value index): data that differ from the original at float
// rounding (one unit in the last place), to check that a fit's result does
// not depend on rounding. Seed 0 leaves the data as they are.
void perturb(lobe::Btf& btf, std::uint64_t seed);

}  // namespace lobe::synth
