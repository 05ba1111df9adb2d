#pragma once
// The C++ twin of the std140 `Scene` block of shaders/render/scene_block.glsl.

#include <cstddef>
#include <cstdint>

#include "Renderer.h"

namespace lobe::gpu::render {

// Lights a scene program is compiled for (LOBE_MAX_LIGHTS).
inline constexpr int kMaxLights = Renderer::kMaxLights;

struct SceneBlock {
  float viewProjection[16];  // column-major mat4
  float eye[4];
  float uvTiling[4];
  float lightDirection[kMaxLights][4];
  float lightIrradiance[kMaxLights][4];
  std::int32_t lightCount[4];
};
// std140: a mat4 is 4 vec4 columns, every vec4 (alone or in an array) 16-aligned.
static_assert(offsetof(SceneBlock, eye) == 64);
static_assert(offsetof(SceneBlock, uvTiling) == 80);
static_assert(offsetof(SceneBlock, lightDirection) == 96);
static_assert(offsetof(SceneBlock, lightIrradiance) == 96 + 16 * kMaxLights);
static_assert(offsetof(SceneBlock, lightCount) == 96 + 32 * kMaxLights);
static_assert(sizeof(SceneBlock) == 112 + 32 * kMaxLights);

}  // namespace lobe::gpu::render
