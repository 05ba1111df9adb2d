#pragma once
// Texture units and uniform-block bindings shared by the render classes and the
// render/ shaders. The shaders see them as #defines made here (renderDefines), so
// no binding number is written twice.

#include "GlProgram.h"

namespace lobe::gpu::render {

// Parameter textures of section 6.3: one 2D array per category.
inline constexpr int kUnitMu = 0;
inline constexpr int kUnitCentre = 1;
inline constexpr int kUnitAlpha = 2;
// Nearest-direction candidate grids of the raw BTF (lights, views).
inline constexpr int kUnitLightCandidates = 3;
inline constexpr int kUnitViewCandidates = 4;
// The raw BTF pages: kUnitRaw + page, as many pages as RawBtfTextures needs.
inline constexpr int kUnitRaw = 5;
// Section 6.3's synthesized coordinate map S: the last unit GL 4.3 guarantees (16).
inline constexpr int kUnitSynthesis = 15;

inline constexpr int kBlockScene = 0;
inline constexpr int kBlockRawDirections = 1;

inline Defines bindingDefines() {
  return {{"LOBE_UNIT_MU", std::to_string(kUnitMu)},
          {"LOBE_UNIT_CENTRE", std::to_string(kUnitCentre)},
          {"LOBE_UNIT_ALPHA", std::to_string(kUnitAlpha)},
          {"LOBE_UNIT_LIGHT_CANDIDATES", std::to_string(kUnitLightCandidates)},
          {"LOBE_UNIT_VIEW_CANDIDATES", std::to_string(kUnitViewCandidates)},
          {"LOBE_UNIT_RAW", std::to_string(kUnitRaw)},
          {"LOBE_UNIT_SYNTHESIS", std::to_string(kUnitSynthesis)},
          {"LOBE_BLOCK_SCENE", std::to_string(kBlockScene)},
          {"LOBE_BLOCK_RAW_DIRECTIONS", std::to_string(kBlockRawDirections)}};
}

}  // namespace lobe::gpu::render
