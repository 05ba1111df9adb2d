#pragma once
// What a render is asked for, without GL: the order of filtering and
// reconstruction (section 6.3), the texture filter, the lights. Shared by the
// renderer (gpu/src/Renderer.h), its CPU reference (SliceReference.h) and the
// GL-free MaterialRenderer that `lobe render` and the 3D preview drive.

#include <Eigen/Core>
#include <optional>

namespace lobe::gpu {

enum class TextureFilter {
  Trilinear,  // GL_LINEAR_MIPMAP_LINEAR: the renderer's default
  Nearest,    // GL_NEAREST_MIPMAP_NEAREST: texels as stored (tests, "show texels")
};

// FilterThenReconstruct: the hardware filters the parameters (trilinear over the
// pyramid's mips), then rho^ of Eq. (8)/(11) per pixel; the paper's method, about
// 6x faster. ReconstructThenFilter: rho^ at the 8 texels the trilinear filter
// would read, blended with its weights; the reference for quality. RawData: the
// measured BTF, 9 nearest pairs per light. The values are the shader's LOBE_MODE_*.
enum class RenderMode : int { FilterThenReconstruct = 0, ReconstructThenFilter = 1, RawData = 2 };
const char* toString(RenderMode mode);  // "filter", "reconstruct", "raw"

// Directional lights one scene render takes at most.
inline constexpr int kMaxDirectionalLights = 8;

struct DirectionalLight {
  Eigen::Vector3f direction{0.0f, 1.0f, 0.0f};   // world, towards the light (normalised on use)
  Eigen::Vector3f irradiance{1.0f, 1.0f, 1.0f};  // E, RGB
};

struct RenderOptions {
  RenderMode mode = RenderMode::FilterThenReconstruct;
  TextureFilter filter = TextureFilter::Trilinear;  // FilterThenReconstruct and RawData
  // A fixed (fractional) mip level instead of the hardware's level of detail.
  std::optional<float> lod;
};

}  // namespace lobe::gpu
