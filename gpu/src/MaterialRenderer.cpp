#include "lobe/gpu/MaterialRenderer.h"

#include <epoxy/gl.h>

#include <optional>
#include <string>

#include "GlMesh.h"
#include "OffscreenTarget.h"
#include "ParameterTextures.h"
#include "RawBtfTextures.h"
#include "Renderer.h"
#include "SynthesisTexture.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/io/BtfSource.h"

namespace lobe::gpu {

MeasuredData MeasuredData::read(const io::BtfSource& source) {
  MeasuredData d;
  d.width = source.width();
  d.height = source.height();
  d.sampling = source.sampling();
  const std::size_t n = std::size_t(d.width) * std::size_t(d.height) * 3;
  d.rgb.resize(n * std::size_t(source.pairCount()));
  std::vector<float> pair(n);
  for (int k = 0; k < source.pairCount(); ++k) {
    source.readPair(k, pair.data());
    Imath::half* dst = d.rgb.data() + std::size_t(k) * n;
    for (std::size_t i = 0; i < n; ++i) dst[i] = Imath::half(pair[i]);
  }
  return d;
}

// Declared in the order they must go: the context last.
// The context comes first: members are destroyed in reverse order, so every GL
// object goes before the context that holds it.
struct MaterialRenderer::Gpu {
  std::unique_ptr<GlContext> context;
  std::unique_ptr<ParameterTextures> parameters;
  std::unique_ptr<RawBtfTextures> measured;
  std::optional<synth::CoordinateMap> synthesisMap;
  std::unique_ptr<SynthesisTexture> synthesis;  // of synthesisMap, for the present parameters
  std::unique_ptr<Renderer> renderer;           // null when a source changed since it was made
  std::unique_ptr<Renderer> sampleRenderer;     // raw data beside a synthesized surface: no S
  std::unique_ptr<GlMesh> mesh;
  std::unique_ptr<OffscreenTarget> target;

  void uploadSynthesis() {
    renderer.reset();
    sampleRenderer.reset();
    synthesis.reset();
    if (synthesisMap && parameters)
      synthesis =
          std::make_unique<SynthesisTexture>(*context, *synthesisMap, parameters->mipCount());
  }
  Renderer& current() {
    if (!renderer)
      renderer =
          std::make_unique<Renderer>(*context, parameters.get(), measured.get(), synthesis.get());
    return *renderer;
  }
  // Raw data is not read through S: with a synthesized surface, the measured sample
  // is tiled at the same texel density instead (the scene's uvTiling times the
  // surface's size in samples).
  Renderer& forMode(RenderMode mode, Eigen::Vector2f& uvTiling) {
    if (mode != RenderMode::RawData || !synthesis) return current();
    uvTiling = uvTiling.cwiseProduct(
        Eigen::Vector2f(float(synthesis->width()) / float(synthesis->sampleWidth()),
                        float(synthesis->height()) / float(synthesis->sampleHeight())));
    if (!sampleRenderer)
      sampleRenderer = std::make_unique<Renderer>(*context, parameters.get(), measured.get());
    return *sampleRenderer;
  }
  const OffscreenTarget& targetOf(int width, int height) {
    if (!target || target->width() != width || target->height() != height)
      target = std::make_unique<OffscreenTarget>(*context, width, height);
    return *target;
  }
};

MaterialRenderer::MaterialRenderer(std::unique_ptr<Gpu> gpu) : gpu_(std::move(gpu)) {}

MaterialRenderer::~MaterialRenderer() = default;

std::unique_ptr<MaterialRenderer> MaterialRenderer::headless() {
  auto gpu = std::make_unique<Gpu>();
  gpu->context = GlContext::createHeadless();
  return std::unique_ptr<MaterialRenderer>(new MaterialRenderer(std::move(gpu)));
}

std::unique_ptr<MaterialRenderer> MaterialRenderer::onCurrentContext() {
  auto gpu = std::make_unique<Gpu>();
  gpu->context = GlContext::adoptCurrent();
  return std::unique_ptr<MaterialRenderer>(new MaterialRenderer(std::move(gpu)));
}

std::string MaterialRenderer::glRenderer() const {
  return gpu_->context->renderer();
}
std::string MaterialRenderer::glVersion() const {
  return gpu_->context->version();
}

void MaterialRenderer::setParameters(const ParameterMips* mips) {
  gpu_->renderer.reset();
  gpu_->sampleRenderer.reset();
  gpu_->parameters.reset();
  gpu_->synthesis.reset();
  if (mips) gpu_->parameters = std::make_unique<ParameterTextures>(*gpu_->context, *mips);
  // A map made for another sample does not apply to these parameters.
  const auto& map = gpu_->synthesisMap;
  if (map && mips &&
      (map->sampleWidth != mips->mip(0).width || map->sampleHeight != mips->mip(0).height))
    gpu_->synthesisMap.reset();
  gpu_->uploadSynthesis();
}

void MaterialRenderer::setSynthesis(const synth::CoordinateMap* map) {
  if (map && gpu_->parameters &&
      (map->sampleWidth != gpu_->parameters->width() ||
       map->sampleHeight != gpu_->parameters->height()))
    throw GpuError("render: the synthesis map was made for a " + std::to_string(map->sampleWidth) +
                   "x" + std::to_string(map->sampleHeight) + " sample, the parameters are " +
                   std::to_string(gpu_->parameters->width()) + "x" +
                   std::to_string(gpu_->parameters->height()));
  if (map) {
    gpu_->synthesisMap = *map;
  } else {
    gpu_->synthesisMap.reset();
  }
  gpu_->uploadSynthesis();
}

bool MaterialRenderer::hasSynthesis() const {
  return gpu_->synthesisMap.has_value();
}

void MaterialRenderer::setMeasured(const io::BtfSource& source) {
  gpu_->renderer.reset();
  gpu_->sampleRenderer.reset();
  gpu_->measured.reset();
  gpu_->measured = std::make_unique<RawBtfTextures>(*gpu_->context, source);
}

void MaterialRenderer::setMeasured(const MeasuredData& data) {
  gpu_->renderer.reset();
  gpu_->sampleRenderer.reset();
  gpu_->measured.reset();
  gpu_->measured = std::make_unique<RawBtfTextures>(*gpu_->context, data);
}

void MaterialRenderer::clearMeasured() {
  gpu_->renderer.reset();
  gpu_->sampleRenderer.reset();
  gpu_->measured.reset();
}

bool MaterialRenderer::hasParameters() const {
  return gpu_->parameters != nullptr;
}
bool MaterialRenderer::hasMeasured() const {
  return gpu_->measured != nullptr;
}

void MaterialRenderer::setMesh(const Mesh& mesh) {
  gpu_->mesh = std::make_unique<GlMesh>(*gpu_->context, mesh);
}

void MaterialRenderer::prepare() {
  if (gpu_->parameters || gpu_->measured) gpu_->current().prepare();
}

std::vector<float> MaterialRenderer::renderSlice(int width, int height, const Eigen::Vector3f& l,
                                                 const Eigen::Vector3f& v,
                                                 const RenderOptions& options) {
  const OffscreenTarget& target = gpu_->targetOf(width, height);
  gpu_->current().renderSlice(target, l, v, options);
  return target.readRgb();
}

std::vector<float> MaterialRenderer::renderScene(int width, int height, const Camera& camera,
                                                 std::span<const DirectionalLight> lights,
                                                 const RenderOptions& options,
                                                 const Eigen::Vector2f& uvTiling) {
  if (!gpu_->mesh) throw GpuError("render: no mesh was set for the scene");
  const OffscreenTarget& target = gpu_->targetOf(width, height);
  Eigen::Vector2f tiling = uvTiling;
  Renderer& renderer = gpu_->forMode(options.mode, tiling);
  renderer.renderScene(target, *gpu_->mesh, camera, lights, options, tiling);
  return target.readRgb();
}

void MaterialRenderer::discardPendingErrors() const {
  while (glGetError() != GL_NO_ERROR) {
  }
}

void MaterialRenderer::restoreHostState(unsigned framebuffer, int width, int height) const {
  glBindFramebuffer(GL_FRAMEBUFFER, framebuffer);
  glBindVertexArray(0);
  glUseProgram(0);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_CULL_FACE);
  glActiveTexture(GL_TEXTURE0);
  glViewport(0, 0, width, height);
}

}  // namespace lobe::gpu
