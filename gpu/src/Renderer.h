#pragma once
// The real-time BTF renderer of section 6.3: texture-space slices and scenes (a
// mesh, an orbit camera, directional lights) drawn into an OffscreenTarget, from
// the parameter textures in one of two orders, or from the measured data:
//
//   FilterThenReconstruct  the hardware filters the parameters (trilinear over the
//                          pyramid's mips), then rho^ of Eq. (8)/(11) per pixel.
//                          The paper's method and the default: about 6x faster.
//   ReconstructThenFilter  rho^ at the 8 texels the trilinear filter would read,
//                          blended with its weights: the reference for quality.
//   RawData                the measured BTF, 9 nearest pairs per light.
//
// Shading is L_o = sum_i E_i rho(l_i, v) in the tangent frame; measured BTFs hold
// the cosine; lights below the horizon add 0. One thread: the context's.

#include <Eigen/Core>
#include <map>
#include <optional>
#include <span>

#include "GlMesh.h"
#include "GlProgram.h"
#include "OffscreenTarget.h"
#include "ParameterTextures.h"
#include "RawBtfTextures.h"
#include "SynthesisTexture.h"
#include "lobe/gpu/Camera.h"
#include "lobe/gpu/RenderTypes.h"

namespace lobe::gpu {

class Renderer {
 public:
  static constexpr int kMaxLights = kMaxDirectionalLights;
  // Either source may be null; rendering a mode without its source throws GpuError.
  // With `synthesis` (section 6.3's coordinate map S), the parameter modes render a
  // surface of S's size read through S: uv spans the surface, a slice at S's size is
  // one pixel per surface texel, and a scene's uvTiling repeats the surface. Raw data
  // is not read through S (GpuError).
  Renderer(GlContext& context, const ParameterTextures* parameters, const RawBtfTextures* raw,
           const SynthesisTexture* synthesis = nullptr);
  ~Renderer();

  // rho(l, v) over the whole texture (uv in [0, 1]^2, clamped at the edges) at the
  // target's size: one pixel per texel at the finest level's size. l and v in the
  // tangent frame, unit.
  void renderSlice(const OffscreenTarget& target, const Eigen::Vector3f& l,
                   const Eigen::Vector3f& v, const RenderOptions& options = {});

  // A mesh seen by `camera`, lit by up to kMaxLights directional lights; the sample
  // repeats uvTiling times over the mesh's uv.
  void renderScene(const OffscreenTarget& target, const GlMesh& mesh, const Camera& camera,
                   std::span<const DirectionalLight> lights, const RenderOptions& options = {},
                   const Eigen::Vector2f& uvTiling = Eigen::Vector2f(1.0f, 1.0f));

  // Compiles (and caches) the program of every mode that has its source, so the
  // first frame does not pay for it (benchmarks, the GUI at start).
  void prepare();

 private:
  const GlProgram& program(bool scene, RenderMode mode);
  void bindSources(RenderMode mode, const RenderOptions& options, bool repeat, const GlProgram& p);

  GlContext& context_;
  const ParameterTextures* parameters_;
  const RawBtfTextures* raw_;
  const SynthesisTexture* synthesis_;
  std::map<std::pair<bool, int>, GlProgram> programs_;
  GlVertexArray emptyVao_;  // core profile draws need a vertex array, even without attributes
  GlBuffer sceneBlock_;
};

}  // namespace lobe::gpu
