#pragma once
// The renderer of section 6.3 behind a GL-free interface: what `lobe render` and
// lobe-studio's 3D preview drive with sizes, a camera, lights and a mode. It owns
// the GPU side (the parameter textures, the measured data's textures, the mesh,
// the offscreen target, the programs) in one context: a headless one it creates,
// or the one current when it is made (a QOpenGLWidget's). Every call comes from
// that context's thread, with the context current.

#include <Imath/half.h>

#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "lobe/btf/Sampling.h"
#include "lobe/gpu/Camera.h"
#include "lobe/gpu/Mesh.h"
#include "lobe/gpu/ParameterMips.h"
#include "lobe/gpu/RenderTypes.h"
#include "lobe/synth/CoordinateSynthesis.h"

namespace lobe::io {
class BtfSource;
}

namespace lobe::gpu {

// Every measured pair of a BTF in memory, as the GPU will hold it (half floats):
// read on a worker thread, so that the GL thread only uploads.
struct MeasuredData {
  int width = 0, height = 0;
  Sampling sampling;
  std::vector<Imath::half> rgb;  // pair-major: K images of width x height RGB

  // Reads every pair of `source` (slow for a large BTF). Throws InputError for
  // unreadable data.
  static MeasuredData read(const io::BtfSource& source);
};

class MaterialRenderer {
 public:
  // On a headless context of its own, current on the calling thread. Throws
  // GpuUnavailable where there is no OpenGL 4.3 core.
  static std::unique_ptr<MaterialRenderer> headless();
  // On the context current on the calling thread (adopted, not owned).
  static std::unique_ptr<MaterialRenderer> onCurrentContext();
  ~MaterialRenderer();
  MaterialRenderer(const MaterialRenderer&) = delete;
  MaterialRenderer& operator=(const MaterialRenderer&) = delete;

  std::string glRenderer() const;  // GL_RENDERER
  std::string glVersion() const;   // GL_VERSION

  // The fitted parameters to render (uploaded now); nullptr removes them.
  void setParameters(const ParameterMips* mips);
  // The measured data for RenderMode::RawData, uploaded now: streamed pair by pair
  // from a source, or from data read beforehand. Throws GpuError if the driver
  // cannot hold it.
  void setMeasured(const io::BtfSource& source);
  void setMeasured(const MeasuredData& data);
  void clearMeasured();
  // Section 6.3's coordinate map S (kept, and uploaded again with new parameters):
  // renderSlice and renderScene then draw the surface S covers, reading the
  // parameters through S (gpu/src/Renderer.h); nullptr goes back to the sample.
  // RawData scenes then tile the measured sample at the same texel density.
  void setSynthesis(const synth::CoordinateMap* map);
  bool hasSynthesis() const;
  bool hasParameters() const;
  bool hasMeasured() const;
  // The mesh of renderScene (uploaded now).
  void setMesh(const Mesh& mesh);
  // Compiles every program that the present sources can use, so that the first
  // frame does not pay for it.
  void prepare();

  // rho(l, v) over the whole texture at width x height (one pixel per texel at the
  // finest level's size); l and v in the tangent frame, unit. Linear RGB, top row
  // first.
  std::vector<float> renderSlice(int width, int height, const Eigen::Vector3f& l,
                                 const Eigen::Vector3f& v, const RenderOptions& options);
  // The mesh seen by `camera`, lit by `lights`, the sample repeated uvTiling times.
  std::vector<float> renderScene(int width, int height, const Camera& camera,
                                 std::span<const DirectionalLight> lights,
                                 const RenderOptions& options, const Eigen::Vector2f& uvTiling);

  // For a host that draws with GL around these renders (QPainter on a
  // QOpenGLWidget): discard the GL errors others left, so that this renderer's
  // checks report only its own; and afterwards hand back the state QPainter
  // expects: `framebuffer` bound, no program or vertex array, depth test and
  // culling off, texture unit 0, a width x height viewport.
  void discardPendingErrors() const;
  void restoreHostState(unsigned framebuffer, int width, int height) const;

 private:
  struct Gpu;
  explicit MaterialRenderer(std::unique_ptr<Gpu> gpu);
  std::unique_ptr<Gpu> gpu_;
};

}  // namespace lobe::gpu
