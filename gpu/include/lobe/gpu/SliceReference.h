#pragma once
// The CPU twin of Renderer::renderSlice for the parameter modes, in double with
// model::evaluate (the project's reference evaluation): GL's trilinear filter
// (GL_LINEAR_MIPMAP_LINEAR, clamp to edge, the level of detail of a slice) spelled
// out over the same ParameterMips. `lobe render --backend cpu` draws with it, and
// tests/gpu/RendererTest.cpp holds the GL renderer to it.

#include <Eigen/Core>
#include <array>
#include <optional>
#include <vector>

#include "lobe/gpu/ParameterMips.h"
#include "lobe/gpu/RenderTypes.h"

namespace lobe::gpu {

class SliceReference {
 public:
  explicit SliceReference(const ParameterMips& mips) : mips_(mips) {}

  // One filter tap: a stored texel of a mip and its weight.
  struct Tap {
    int mip, x, y;
    double weight;
  };
  // The level of detail GL computes for a width x height slice: log2 of the texels
  // per pixel of the finest mip (the larger axis), clamped to the mips.
  double levelOfDetail(int width, int height) const;
  // The taps of GL's filter at uv (texture space, [0, 1]^2) and level of detail lod.
  std::vector<Tap> taps(double u, double v, double lod, TextureFilter filter) const;

  // rho at the centre of each pixel, top row first (RGB, width x height), for
  // FilterThenReconstruct (blend the parameters, then Eq. (8)/(11)) or
  // ReconstructThenFilter (Eq. (8)/(11) per tap, then blend). RawData: InputError.
  std::vector<float> render(int width, int height, const Eigen::Vector3d& l,
                            const Eigen::Vector3d& v, const RenderOptions& options = {}) const;
  // The same for one pixel's uv and lod (tests).
  Eigen::Vector3d evaluate(double u, double v, double lod, const Eigen::Vector3d& l,
                           const Eigen::Vector3d& w, const RenderOptions& options) const;

 private:
  const ParameterMips& mips_;
};

}  // namespace lobe::gpu
