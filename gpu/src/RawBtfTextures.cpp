#include "RawBtfTextures.h"

#include <Imath/half.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "RenderBindings.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/io/BtfSource.h"

namespace lobe::gpu {

namespace {

// One vec4 of the std140 RawDirections block (render/raw_btf.glsl): arrays of vec4
// have a 16-byte stride in std140.
struct Std140Vec4 {
  float x, y, z, w;
};
static_assert(sizeof(Std140Vec4) == 16);

std::vector<Eigen::Vector3f> unitVectors(const std::vector<Direction>& dirs) {
  std::vector<Eigen::Vector3f> out;
  for (const Direction& d : dirs) out.push_back(d.w.normalized().cast<float>());
  return out;
}

// The candidate grid as an RGBA16UI array: layer c / 4 holds candidates c..c+3.
GlTexture uploadCandidates(const NearestDirections& nd) {
  GlTexture tex = createTexture(GL_TEXTURE_2D_ARRAY);
  const int G = nd.gridSize(), C = nd.candidateCount(), layers = C / 4;
  glTexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_RGBA16UI, G, G, layers);
  std::vector<std::uint16_t> data(std::size_t(G) * std::size_t(G) * std::size_t(C));
  for (int layer = 0; layer < layers; ++layer)
    for (int cell = 0; cell < G * G; ++cell)
      for (int i = 0; i < 4; ++i)
        data[(std::size_t(layer) * std::size_t(G * G) + std::size_t(cell)) * 4 + std::size_t(i)] =
            nd.candidates()[std::size_t(cell) * std::size_t(C) + std::size_t(4 * layer + i)];
  glPixelStorei(GL_UNPACK_ALIGNMENT, 2);
  glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, 0, G, G, layers, GL_RGBA_INTEGER, GL_UNSIGNED_SHORT,
                  data.data());
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAX_LEVEL, 0);
  return tex;
}

std::string exactFloat(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", double(v));
  return buf;
}

int mipCountFor(int w, int h) {
  int n = 1;
  while (std::max(w, h) >> n) ++n;
  return n;
}

}  // namespace

RawBtfTextures::RawBtfTextures(GlContext& context, const io::BtfSource& source, int maxPageLayers)
    : RawBtfTextures(
          context, source.width(), source.height(), source.sampling(),
          [&source](int k, float* rgb) { source.readPair(k, rgb); }, maxPageLayers) {}

RawBtfTextures::RawBtfTextures(GlContext& context, const MeasuredData& data, int maxPageLayers)
    : RawBtfTextures(
          context, data.width, data.height, data.sampling,
          [&data](int k, float* rgb) {
            const std::size_t n = std::size_t(data.width) * std::size_t(data.height) * 3;
            const Imath::half* src = data.rgb.data() + std::size_t(k) * n;
            for (std::size_t i = 0; i < n; ++i) rgb[i] = float(src[i]);
          },
          maxPageLayers) {}

RawBtfTextures::RawBtfTextures(GlContext& context, int width, int height, const Sampling& sampling,
                               const PairReader& readPair, int maxPageLayers)
    : width_(width), height_(height), sampling_(sampling) {
  context.checkCurrent();
  const int K = sampling_.pairCount();
  pageLayers_ = maxPageLayers > 0 ? std::min(maxPageLayers, context.maxArrayTextureLayers())
                                  : context.maxArrayTextureLayers();
  pageLayers_ = std::min(pageLayers_, K);
  if (width_ > context.maxTextureSize() || height_ > context.maxTextureSize())
    throw GpuError("raw BTF: " + std::to_string(width_) + "x" + std::to_string(height_) +
                   " texels, the driver allows " + std::to_string(context.maxTextureSize()));
  lights_ = std::make_unique<NearestDirections>(unitVectors(sampling_.lights()));
  views_ = std::make_unique<NearestDirections>(unitVectors(sampling_.views()));

  const std::size_t texels = std::size_t(width_) * std::size_t(height_);
  std::vector<float> rgb(texels * 3);
  std::vector<Imath::half> rgba(texels * 4);
  const int levels = mipCountFor(width_, height_);
  for (int first = 0; first < K; first += pageLayers_) {
    const int layers = std::min(pageLayers_, K - first);
    GlTexture page = createTexture(GL_TEXTURE_2D_ARRAY);
    glTexStorage3D(GL_TEXTURE_2D_ARRAY, levels, GL_RGBA16F, width_, height_, layers);
    // Out of memory shows here rather than at the first draw.
    checkGlError("raw BTF storage (too large for the GPU?)");
    glPixelStorei(GL_UNPACK_ALIGNMENT, 2);
    for (int layer = 0; layer < layers; ++layer) {
      readPair(first + layer, rgb.data());
      for (std::size_t t = 0; t < texels; ++t) {
        for (int c = 0; c < 3; ++c)
          rgba[4 * t + std::size_t(c)] = Imath::half(rgb[3 * t + std::size_t(c)]);
        rgba[4 * t + 3] = Imath::half(0.0f);
      }
      glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, layer, width_, height_, 1, GL_RGBA,
                      GL_HALF_FLOAT, rgba.data());
    }
    glGenerateMipmap(GL_TEXTURE_2D_ARRAY);
    pages_.push_back(std::move(page));
  }
  lightCandidates_ = uploadCandidates(*lights_);
  viewCandidates_ = uploadCandidates(*views_);

  GLint maxBlock = 0;
  glGetIntegerv(GL_MAX_UNIFORM_BLOCK_SIZE, &maxBlock);
  const std::size_t blockBytes = std::size_t(lights_->size() + views_->size()) * sizeof(Std140Vec4);
  if (blockBytes > std::size_t(maxBlock))
    throw GpuError("raw BTF: " + std::to_string(lights_->size() + views_->size()) +
                   " directions need a " + std::to_string(blockBytes) +
                   "-byte uniform block, the driver allows " + std::to_string(maxBlock));
  std::vector<Std140Vec4> block;
  for (const auto* nd : {lights_.get(), views_.get()})
    for (const Eigen::Vector3f& d : nd->directions()) block.push_back({d.x(), d.y(), d.z(), 0.0f});
  directions_ =
      createBuffer(GLsizeiptr(block.size() * sizeof(Std140Vec4)), block.data(), GL_STATIC_DRAW);
  glBindTexture(GL_TEXTURE_2D_ARRAY, 0);
  checkGlError("RawBtfTextures upload");
}

Defines RawBtfTextures::defines() const {
  return {{"LOBE_RAW_PAGES", std::to_string(pages())},
          {"LOBE_RAW_PAGE_LAYERS", std::to_string(pageLayers_)},
          {"LOBE_RAW_LIGHTS", std::to_string(lights_->size())},
          {"LOBE_RAW_VIEWS", std::to_string(views_->size())},
          {"LOBE_RAW_LIGHT_GRID", std::to_string(lights_->gridSize())},
          {"LOBE_RAW_VIEW_GRID", std::to_string(views_->gridSize())},
          {"LOBE_RAW_LIGHT_CANDIDATES", std::to_string(lights_->candidateCount())},
          {"LOBE_RAW_VIEW_CANDIDATES", std::to_string(views_->candidateCount())},
          {"LOBE_RAW_NONE", std::to_string(NearestDirections::kNone)},
          {"LOBE_RAW_EPSILON", exactFloat(NearestDirections::kEpsilon)}};
}

void RawBtfTextures::bind(TextureFilter filter, bool repeat) const {
  const GLint minFilter =
      filter == TextureFilter::Trilinear ? GL_LINEAR_MIPMAP_LINEAR : GL_NEAREST_MIPMAP_NEAREST;
  const GLint magFilter = filter == TextureFilter::Trilinear ? GL_LINEAR : GL_NEAREST;
  const GLint wrap = repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
  for (int p = 0; p < pages(); ++p) {
    glActiveTexture(GLenum(GL_TEXTURE0 + render::kUnitRaw + p));
    glBindTexture(GL_TEXTURE_2D_ARRAY, pages_[std::size_t(p)].get());
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, minFilter);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, magFilter);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_S, wrap);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_WRAP_T, wrap);
  }
  glActiveTexture(GLenum(GL_TEXTURE0 + render::kUnitLightCandidates));
  glBindTexture(GL_TEXTURE_2D_ARRAY, lightCandidates_.get());
  glActiveTexture(GLenum(GL_TEXTURE0 + render::kUnitViewCandidates));
  glBindTexture(GL_TEXTURE_2D_ARRAY, viewCandidates_.get());
  glActiveTexture(GL_TEXTURE0);
  glBindBufferBase(GL_UNIFORM_BUFFER, render::kBlockRawDirections, directions_.get());
}

}  // namespace lobe::gpu
