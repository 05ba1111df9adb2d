#include "Renderer.h"

#include <algorithm>
#include <cstring>
#include <string>

#include "RenderBindings.h"
#include "SceneBlock.h"
#include "lobe/gpu/GlContext.h"

namespace lobe::gpu {

const char* toString(RenderMode mode) {
  switch (mode) {
    case RenderMode::FilterThenReconstruct:
      return "filter";
    case RenderMode::ReconstructThenFilter:
      return "reconstruct";
    case RenderMode::RawData:
      return "raw";
  }
  return "?";
}

Renderer::Renderer(GlContext& context, const ParameterTextures* parameters,
                   const RawBtfTextures* raw, const SynthesisTexture* synthesis)
    : context_(context), parameters_(parameters), raw_(raw), synthesis_(synthesis) {
  context_.checkCurrent();
  emptyVao_ = createVertexArray();
  sceneBlock_ = createBuffer(sizeof(render::SceneBlock), nullptr, GL_DYNAMIC_DRAW);
  checkGlError("Renderer");
}

Renderer::~Renderer() = default;

const GlProgram& Renderer::program(bool scene, RenderMode mode) {
  const auto key = std::make_pair(scene, int(mode));
  if (auto it = programs_.find(key); it != programs_.end()) return it->second;
  if (mode == RenderMode::RawData && !raw_)
    throw GpuError("renderer: raw-data rendering needs the measured BTF");
  if (mode != RenderMode::RawData && !parameters_)
    throw GpuError(std::string("renderer: ") + toString(mode) + " rendering needs parameters");
  if (mode == RenderMode::RawData && synthesis_)
    throw GpuError("renderer: raw-data rendering reads the sample, not a synthesized surface");
  // Raw-data programs still include the parameter accessors (one shading file); a
  // 1-lobe layout keeps them small when there are no parameters.
  const ParameterLayout L = parameters_ ? parameters_->layout() : ParameterLayout{1, 1};
  Defines defines = layoutDefines(L.J, L.Np);
  const Defines bindings = render::bindingDefines();
  defines.insert(defines.end(), bindings.begin(), bindings.end());
  defines.insert(defines.end(), {{"LOBE_MAX_LIGHTS", std::to_string(kMaxLights)},
                                 {"LOBE_MODE_FILTER_THEN_RECONSTRUCT",
                                  std::to_string(int(RenderMode::FilterThenReconstruct))},
                                 {"LOBE_MODE_RECONSTRUCT_THEN_FILTER",
                                  std::to_string(int(RenderMode::ReconstructThenFilter))},
                                 {"LOBE_MODE_RAW_DATA", std::to_string(int(RenderMode::RawData))},
                                 {"LOBE_RENDER_MODE", std::to_string(int(mode))},
                                 {"LOBE_SYNTHESIS", synthesis_ ? "1" : "0"}});
  if (mode == RenderMode::RawData) {
    const Defines raw = raw_->defines();
    defines.insert(defines.end(), raw.begin(), raw.end());
  }
  GlProgram p = scene ? GlProgram::graphics("render/scene.vert", "render/scene.frag", defines)
                      : GlProgram::graphics("render/slice.vert", "render/slice.frag", defines);
  return programs_.emplace(key, std::move(p)).first->second;
}

void Renderer::prepare() {
  for (RenderMode mode : {RenderMode::FilterThenReconstruct, RenderMode::ReconstructThenFilter,
                          RenderMode::RawData}) {
    if ((mode == RenderMode::RawData) ? !raw_ || synthesis_ : !parameters_) continue;
    program(false, mode);
    program(true, mode);
  }
}

void Renderer::bindSources(RenderMode mode, const RenderOptions& options, bool repeat,
                           const GlProgram& p) {
  if (mode == RenderMode::RawData)
    raw_->bind(options.filter, repeat);
  else
    parameters_->bind(options.filter, repeat);
  if (synthesis_) synthesis_->bind();
  glUniform1f(p.uniform("btfLod"), options.lod ? std::max(*options.lod, 0.0f) : -1.0f);
  glUniform1i(p.uniform("btfRepeat"), repeat ? 1 : 0);
}

void Renderer::renderSlice(const OffscreenTarget& target, const Eigen::Vector3f& l,
                           const Eigen::Vector3f& v, const RenderOptions& options) {
  context_.checkCurrent();
  const GlProgram& p = program(false, options.mode);
  target.bindAndClear();
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  p.use();
  bindSources(options.mode, options, false, p);
  const Eigen::Vector3f ln = l.normalized(), vn = v.normalized();
  glUniform3f(p.uniform("sliceLight"), ln.x(), ln.y(), ln.z());
  glUniform3f(p.uniform("sliceView"), vn.x(), vn.y(), vn.z());
  glUniform2f(p.uniform("sliceSize"), float(target.width()), float(target.height()));
  glBindVertexArray(emptyVao_.get());
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  checkGlError("Renderer::renderSlice");
}

void Renderer::renderScene(const OffscreenTarget& target, const GlMesh& mesh, const Camera& camera,
                           std::span<const DirectionalLight> lights, const RenderOptions& options,
                           const Eigen::Vector2f& uvTiling) {
  context_.checkCurrent();
  if (lights.size() > std::size_t(kMaxLights))
    throw GpuError("renderer: " + std::to_string(lights.size()) + " lights, at most " +
                   std::to_string(kMaxLights));
  const GlProgram& p = program(true, options.mode);

  render::SceneBlock block{};
  const float aspect = float(target.width()) / float(target.height());
  const Eigen::Matrix4f viewProjection = camera.projection(aspect) * camera.view();
  std::memcpy(block.viewProjection, viewProjection.data(), sizeof block.viewProjection);
  for (int a = 0; a < 3; ++a) block.eye[a] = camera.eye[a];
  block.uvTiling[0] = uvTiling.x();
  block.uvTiling[1] = uvTiling.y();
  for (std::size_t i = 0; i < lights.size(); ++i) {
    const Eigen::Vector3f d = lights[i].direction.normalized();
    for (int a = 0; a < 3; ++a) {
      block.lightDirection[i][a] = d[a];
      block.lightIrradiance[i][a] = lights[i].irradiance[a];
    }
  }
  block.lightCount[0] = int(lights.size());
  glBindBuffer(GL_UNIFORM_BUFFER, sceneBlock_.get());
  glBufferSubData(GL_UNIFORM_BUFFER, 0, sizeof block, &block);
  glBindBuffer(GL_UNIFORM_BUFFER, 0);
  glBindBufferBase(GL_UNIFORM_BUFFER, render::kBlockScene, sceneBlock_.get());

  target.bindAndClear();
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  // Closed meshes: no shading spent on faces the depth test would hide. Open ones
  // (cloth) show both sides.
  if (mesh.twoSided()) {
    glDisable(GL_CULL_FACE);
  } else {
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
    glFrontFace(GL_CCW);
  }
  p.use();
  bindSources(options.mode, options, true, p);
  mesh.draw();
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  checkGlError("Renderer::renderScene");
}

}  // namespace lobe::gpu
