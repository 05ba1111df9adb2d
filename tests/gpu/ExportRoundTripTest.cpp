// Export round trips (docs/EXPORT.md): a project exported, read back with our own
// importer (the manifest and the OpenEXR files through OpenImageIO) and rendered by
// gpu::Renderer equals the project rendered directly: to half precision for the
// full export, within the scene's error budget for a pruned one. The generated
// GLSL compiles on this GL and, rendering the exported arrays, matches the renderer.
// Never skips: no GL 4.3 context is a failure.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "OffscreenTarget.h"
#include "ParameterTextures.h"
#include "Renderer.h"
#include "SynthesisTexture.h"
#include "lobe/btf/Sampling.h"
#include "lobe/export/ExportImporter.h"
#include "lobe/export/Exporter.h"
#include "lobe/gpu/ExportShaderSource.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/ParameterMips.h"
#include "lobe/project/Project.h"

namespace lobe::gpu {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;
namespace fs = std::filesystem;

GlContext& context() {
  static std::unique_ptr<GlContext> ctx = GlContext::createHeadless();
  ctx->makeCurrent();  // other test files in this binary own contexts too
  return *ctx;
}

// A fitted-looking project with what a scene profile can leave out: lobe 0 grey
// and lobe 1's bandwidths spatially constant (both to 0.2 %), lobe 3 negligible (1e-4 of the
// others), the alphas at the fixed halfway/light/view parameterization; every
// other map varies. 16 x 16 texels, 5 pyramid levels.
Project prunableProject() {
  const ParameterLayout L{4, 3};
  Project p;
  p.input = "none";
  p.settings.lobes = L.J;
  p.settings.variates = L.Np;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Vector3d centre[4][3] = {{{0, 0, 1}, {0.3, 0.1, 1}, {-0.2, 0.3, 1}},
                                 {{0.5, 0, 1}, {0, 0, 1}, {0, 0.4, 1}},
                                 {{0, 0.2, 1}, {0.2, -0.2, 1}, {0.1, 0.1, 1}},
                                 {{0.4, 0.4, 1}, {0, 0, 1}, {0, 0, 1}}};
  const double lambda[4] = {24.0, 8.0, 3.0, 5.0};
  const double alpha[3][2] = {{1, 1}, {1, 0}, {0, 1}};
  std::vector<ProjectLevel> levels;
  for (int s = 16; s >= 1; s /= 2) {
    ProjectLevel level{s, s, std::vector<double>(std::size_t(s * s * L.size()))};
    for (int t = 0; t < s * s; ++t) {
      double* x = level.params.data() + std::size_t(t) * L.size();
      const double g = 0.6 + 0.3 * u(rng);
      for (int c = 0; c < 3; ++c) {
        x[L.mu(0, c)] = g * (1.0 + 0.002 * u(rng));  // grey to 0.2 %
        x[L.mu(1, c)] = 0.2 + 0.1 * c + 0.1 * u(rng);
        x[L.mu(2, c)] = 0.3 - 0.05 * c + 0.1 * u(rng);
        x[L.mu(3, c)] = 1e-4 * (0.5 + 0.1 * u(rng));
      }
      for (int j = 0; j < L.J; ++j)
        for (int n = 0; n < L.Np; ++n) {
          const Vector3d xi = centre[j][n].normalized() + 0.1 * Vector3d(u(rng), u(rng), u(rng));
          for (int a = 0; a < 3; ++a) x[L.xi(j, n) + a] = xi[a];
          // Lobe 1's bandwidths vary by 0.2 % only: constant within the budget.
          x[L.lambda(j, n)] = lambda[j] * (1.0 + (j == 1 ? 0.002 : 0.3) * u(rng));
        }
      for (int n = 0; n < L.Np; ++n)
        for (int i = 0; i < 2; ++i) x[L.alpha(n, i)] = alpha[n][i];
    }
    levels.push_back(std::move(level));
  }
  p.width = p.height = 16;
  p.params = levels.front().params;
  for (auto it = levels.rbegin(); it != levels.rend() - 1; ++it) p.levels.push_back(*it);
  return p;
}

fs::path freshDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("lobe-export-gpu-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  return d;
}

exports::ExportReport exportTo(const Project& p, const fs::path& dir,
                               std::optional<exports::SceneProfile> scene) {
  exports::ExportOptions o;
  o.preset = exports::Preset::Exr;
  o.outputDir = dir.string();
  o.input = "none";
  o.scene = std::move(scene);
  o.shaderSource = [](std::string_view path) { return embeddedShaderSource(path); };
  return exports::exportProject(p, o);
}

// A profile with a budget of 0.5 %, the tests' common start.
exports::SceneProfile budgetScene() {
  exports::SceneProfile scene;
  scene.path = "test-scene.json";
  scene.errorBudgetPercent = 0.5;
  return scene;
}

ParameterMips importedMips(const exports::ImportedExport& in) {
  std::vector<ParameterMip> levels;
  for (const exports::ExportLevel& l : in.levels) levels.push_back({l.width, l.height, l.params});
  return ParameterMips(in.layout, std::move(levels));
}

// Pairs spread over the UBO2003 sampling (every 37th: 178 of 6561).
std::vector<std::pair<Vector3f, Vector3f>> slicePairs() {
  const Sampling S = Sampling::ubo2003();
  std::vector<std::pair<Vector3f, Vector3f>> pairs;
  for (int k = 0; k < S.pairCount(); k += 37)
    pairs.push_back({S.light(k).w.cast<float>(), S.view(k).w.cast<float>()});
  return pairs;
}

// Texel-exact slices (nearest filter, one mip) of `mips` at `lod`, size w x h; through
// section 6.3's coordinate map S where `map` is given.
std::vector<std::vector<float>> slices(const ParameterMips& mips, int w, int h, float lod,
                                       const synth::CoordinateMap* map = nullptr) {
  ParameterTextures textures(context(), mips);
  std::optional<SynthesisTexture> synthesis;
  if (map) synthesis.emplace(context(), *map, mips.count());
  Renderer renderer(context(), &textures, nullptr, synthesis ? &*synthesis : nullptr);
  OffscreenTarget target(context(), w, h);
  RenderOptions options;
  options.filter = TextureFilter::Nearest;
  options.lod = lod;
  std::vector<std::vector<float>> out;
  for (const auto& [l, v] : slicePairs()) {
    renderer.renderSlice(target, l, v, options);
    out.push_back(target.readRgb());
  }
  return out;
}

TEST(ExportRoundTrip, FullExrExportRendersLikeTheProjectToHalfPrecision) {
  const Project project = prunableProject();
  const fs::path dir = freshDir("full");
  exportTo(project, dir, std::nullopt);
  const exports::ImportedExport in = exports::importExport(dir.string());
  ASSERT_EQ(in.layout.J, 4);
  ASSERT_EQ(in.levels.size(), 5u);
  const auto direct = slices(ParameterMips::fromProject(project), 16, 16, 0.0f);
  const auto imported = slices(importedMips(in), 16, 16, 0.0f);
  double worst = 0.0, peak = 0.0;
  for (std::size_t s = 0; s < direct.size(); ++s)
    for (std::size_t i = 0; i < direct[s].size(); ++i) {
      peak = std::max(peak, double(std::abs(direct[s][i])));
      // Half precision: 2^-11 relative per stored number; the EXR holds the numbers
      // the renderer uploads, so only a re-normalisation of a centre may move them.
      const double tol = 1e-3 * std::abs(direct[s][i]) + 1e-6;
      worst = std::max(worst, std::abs(double(direct[s][i]) - imported[s][i]) / tol);
    }
  EXPECT_GT(peak, 0.1);  // something was rendered
  EXPECT_LE(worst, 1.0);
  fs::remove_all(dir);
}

TEST(ExportRoundTrip, PrunedExportRendersWithinTheBudget) {
  const Project project = prunableProject();
  const fs::path dir = freshDir("pruned");
  exports::SceneProfile scene = budgetScene();
  scene.maxTexelDensity = 0.5;  // mip 1 and coarser
  const exports::ExportReport report = exportTo(project, dir, scene);
  const exports::ImportedExport in = exports::importExport(dir.string());
  // What this project lets a profile leave out (prunableProject's comment).
  EXPECT_EQ(in.layout.J, 3);
  EXPECT_EQ(in.firstMip, 1);
  EXPECT_EQ(in.levels.size(), 4u);
  EXPECT_EQ(report.json["left_out"]["folded_alphas"].size(), 3u);
  EXPECT_GE(report.json["left_out"]["grey_lobes"].size(), 1u);
  const auto constants = report.json["left_out"]["constant_maps"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(constants.begin(), constants.end(), "lobe1.centre0.lambda"), constants.end());
  EXPECT_LT(report.json["bytes_after"].get<double>(), report.json["bytes_before"].get<double>());

  const auto direct = slices(ParameterMips::fromProject(project), 8, 8, 1.0f);
  const auto imported = slices(importedMips(in), 8, 8, 0.0f);
  double err = 0.0, ref = 0.0;
  for (std::size_t s = 0; s < direct.size(); ++s)
    for (std::size_t i = 0; i < direct[s].size(); ++i) {
      const double d = double(direct[s][i]) - imported[s][i];
      err += d * d;
      ref += double(direct[s][i]) * direct[s][i];
    }
  ASSERT_GT(ref, 0.0);
  const double se = 100.0 * err / ref;
  EXPECT_LE(se, scene.errorBudgetPercent);
  EXPECT_GT(se, 0.0);  // the pruning did change the model
  fs::remove_all(dir);
}

// ---- the generated GLSL on this GL -----------------------------------------------

GLuint compile(GLenum stage, const std::string& text) {
  const GLuint s = glCreateShader(stage);
  const char* src = text.c_str();
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    std::string log(4096, '\0');
    glGetShaderInfoLog(s, GLsizei(log.size()), nullptr, log.data());
    ADD_FAILURE() << "generated shader does not compile:\n" << log.c_str();
  }
  return s;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// How the engine holds section 6.3's S and the arrays: GL's (every mip of S, rows
// from the top); Unreal's (S's finest level alone: LOBE_SYNTHESIS_FROM_FINEST, as
// unreal_fetch.hlsl defines it); Unity's (that, and every image's rows counted from
// the bottom with uv's v flipped to match: LOBE_ROWS_FROM_BOTTOM, unity_fetch.hlsl).
enum class EngineTextures { Gl, FinestSynthesis, RowsFromBottom };

// The rows of a w x h image of `channels` floats per texel, bottom first.
std::vector<float> flipRows(const std::vector<float>& image, int w, int h, int channels) {
  std::vector<float> out(image.size());
  const std::size_t row = std::size_t(w) * std::size_t(channels);
  for (int y = 0; y < h; ++y)
    std::copy_n(image.begin() + std::ptrdiff_t(std::size_t(y) * row), row,
                out.begin() + std::ptrdiff_t(std::size_t(h - 1 - y) * row));
  return out;
}

// Slices of the generated GLSL of the export in `dir` (read back as `in`) at w x h,
// one per slicePairs(), the arrays uploaded as the manifest lays them out and, where
// the export has one, section 6.3's coordinate map S (as `engine` holds them).
std::vector<std::vector<float>> generatedSlices(const fs::path& dir,
                                                const exports::ImportedExport& in, int w, int h,
                                                EngineTextures engine = EngineTextures::Gl) {
  GlContext& ctx = context();
  const std::string generated = slurp(dir / "shaders/lobe_srbf.glsl");
  EXPECT_NE(generated.find("lobeReconstruct"), std::string::npos);
  const bool fromBottom = engine == EngineTextures::RowsFromBottom;
  const bool finestOnly = engine != EngineTextures::Gl;
  const std::string vert = "#version 430 core\n" + embeddedShaderSource("render/slice.vert");
  const std::string frag = "#version 430 core\n" +
                           std::string(finestOnly ? "#define LOBE_SYNTHESIS_FROM_FINEST 1\n" : "") +
                           (fromBottom ? "#define LOBE_ROWS_FROM_BOTTOM 1\n" : "") + generated +
                           "\nuniform vec3 sliceLight;\nuniform vec3 sliceView;\nuniform vec2 "
                           "sliceSize;\nout vec4 colour;\nvoid main() {\n  vec2 uv = "
                           "vec2(gl_FragCoord.x, sliceSize.y - gl_FragCoord.y) / sliceSize;\n" +
                           (fromBottom ? "  uv.y = 1.0 - uv.y;\n" : "") +
                           "  colour = vec4(lobeReconstruct(uv, sliceLight, sliceView), 1.0);\n}\n";
  const GLuint vs = compile(GL_VERTEX_SHADER, vert), fs_ = compile(GL_FRAGMENT_SHADER, frag);
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs_);
  glLinkProgram(program);
  GLint linked = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &linked);
  EXPECT_TRUE(linked);

  // The exported arrays as GL texture arrays, layers and channels as the manifest says.
  const auto& m = in.manifest;
  const char* names[3] = {"coefficients", "centres", "alphas"};
  const char* uniforms[3] = {"lobeCoefficients", "lobeCentres", "lobeAlphas"};
  // The numbers the renderer uploads (ParameterMips re-rounds centres after
  // normalising them), so both sides start from the same floats.
  const ParameterMips uploaded = importedMips(in);
  GLuint tex[3] = {0, 0, 0};
  for (int c = 0; c < 3; ++c) {
    if (!m["textures"].contains(names[c])) continue;
    const int layers = int(m["textures"][names[c]]["layers"].size());
    glGenTextures(1, &tex[c]);
    glActiveTexture(GLenum(GL_TEXTURE0 + c));
    glBindTexture(GL_TEXTURE_2D_ARRAY, tex[c]);
    glTexStorage3D(GL_TEXTURE_2D_ARRAY, GLsizei(in.levels.size()), GL_RGBA32F, in.levels[0].width,
                   in.levels[0].height, layers);
    for (std::size_t mip = 0; mip < in.levels.size(); ++mip) {
      const exports::ExportLevel& l = in.levels[mip];
      const int texels = l.width * l.height;
      std::vector<float> data(std::size_t(texels * layers * 4), 0.0f);
      for (int i = 0; i < in.layout.size(); ++i) {
        const auto& p = m["parameters"][std::size_t(i)];
        if (!p.contains("texture") || p["texture"] != names[c]) continue;
        const int layer = p["layer"],
                  ch = int(std::string("RGBA").find(p["channel"].get<std::string>()));
        for (int t = 0; t < texels; ++t)
          data[std::size_t((layer * texels + t) * 4 + ch)] =
              float(uploaded.mip(int(mip))
                        .params[std::size_t(t) * std::size_t(in.layout.size()) + std::size_t(i)]);
      }
      if (fromBottom)  // each layer's rows, bottom first (layers stack along z)
        for (int layer = 0; layer < layers; ++layer) {
          const auto first = data.begin() + std::ptrdiff_t(layer * texels * 4);
          const std::vector<float> flipped =
              flipRows(std::vector<float>(first, first + texels * 4), l.width, l.height, 4);
          std::copy(flipped.begin(), flipped.end(), first);
        }
      glTexSubImage3D(GL_TEXTURE_2D_ARRAY, GLint(mip), 0, 0, 0, l.width, l.height, layers, GL_RGBA,
                      GL_FLOAT, data.data());
    }
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST_MIPMAP_NEAREST);
    glTexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glUseProgram(program);
    glUniform1i(glGetUniformLocation(program, uniforms[c]), c);
  }
  GLuint synthesisTexture = 0;
  if (in.synthesis) {  // S as the engine would hold it: RG float, unfiltered
    const std::vector<synth::CoordinateMap> mips = synth::coordinateMips(
        *in.synthesis, finestOnly ? 1 : m["texture_synthesis"]["mips"].get<int>());
    glGenTextures(1, &synthesisTexture);
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, synthesisTexture);
    glTexStorage2D(GL_TEXTURE_2D, GLsizei(mips.size()), GL_RG32F, mips[0].width, mips[0].height);
    for (std::size_t mip = 0; mip < mips.size(); ++mip) {
      std::vector<float> xy(mips[mip].xy.begin(), mips[mip].xy.end());
      if (fromBottom) xy = flipRows(xy, mips[mip].width, mips[mip].height, 2);
      glTexSubImage2D(GL_TEXTURE_2D, GLint(mip), 0, 0, mips[mip].width, mips[mip].height, GL_RG,
                      GL_FLOAT, xy.data());
    }
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST_MIPMAP_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glUseProgram(program);
    glUniform1i(glGetUniformLocation(program, "lobeSynthesis"), 3);
  }
  OffscreenTarget target(ctx, w, h);
  GLuint vao = 0;
  glGenVertexArrays(1, &vao);
  std::vector<std::vector<float>> generatedSlices;
  for (const auto& [l, v] : slicePairs()) {
    target.bindAndClear();
    glUseProgram(program);
    for (int c = 0; c < 3; ++c) {
      glActiveTexture(GLenum(GL_TEXTURE0 + c));
      glBindTexture(GL_TEXTURE_2D_ARRAY, tex[c]);
    }
    glActiveTexture(GL_TEXTURE3);
    glBindTexture(GL_TEXTURE_2D, synthesisTexture);
    glUniform3f(glGetUniformLocation(program, "sliceLight"), l.x(), l.y(), l.z());
    glUniform3f(glGetUniformLocation(program, "sliceView"), v.x(), v.y(), v.z());
    glUniform2f(glGetUniformLocation(program, "sliceSize"), float(w), float(h));
    glBindVertexArray(vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    generatedSlices.push_back(target.readRgb());
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  checkGlError("generated export shader");
  glDeleteVertexArrays(1, &vao);
  glDeleteTextures(3, tex);
  glDeleteTextures(1, &synthesisTexture);
  glDeleteProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs_);
  return generatedSlices;
}

// The generated shader's slices equal the renderer's on the same numbers.
// Pixels `margin` or more from the edges of a w x h slice only, where margin > 0 (a
// slice clamps at its edges, the generated shader wraps the surface).
void expectSameSlices(const std::vector<std::vector<float>>& reference,
                      const std::vector<std::vector<float>>& generated, int w = 0, int h = 0,
                      int margin = 0) {
  ASSERT_EQ(reference.size(), generated.size());
  double worst = 0.0, peak = 0.0;
  for (std::size_t s = 0; s < reference.size(); ++s)
    for (std::size_t i = 0; i < reference[s].size(); ++i) {
      const int x = margin ? int(i / 3) % w : 0, y = margin ? int(i / 3) / w : 0;
      if (margin && (x < margin || y < margin || x >= w - margin || y >= h - margin)) continue;
      peak = std::max(peak, double(std::abs(reference[s][i])));
      const double tol = 1e-4 * std::abs(reference[s][i]) + 1e-6;
      worst = std::max(worst, std::abs(double(reference[s][i]) - generated[s][i]) / tol);
    }
  EXPECT_GT(peak, 0.1);
  EXPECT_LE(worst, 1.0);
}

TEST(ExportShader, GeneratedGlslCompilesAndMatchesTheRenderer) {
  const Project project = prunableProject();
  const fs::path dir = freshDir("glsl");
  exports::SceneProfile scene = budgetScene();
  exportTo(project, dir, scene);
  const exports::ImportedExport in = exports::importExport(dir.string());
  EXPECT_FALSE(in.synthesis);
  const int w = in.levels[0].width, h = in.levels[0].height;
  // The renderer on the same numbers (ParameterMips re-rounds to half: they are half).
  expectSameSlices(slices(importedMips(in), w, h, 0.0f), generatedSlices(dir, in, w, h));
  fs::remove_all(dir);
}

// Section 6.3's coordinate map S: the export writes it, the generated GLSL reads the
// arrays through it, and at one pixel per surface texel and minified (the level of
// detail from the surface, the taps blended across synthesized neighbours) it
// renders what the renderer renders through the same S.
TEST(ExportShader, GeneratedGlslReadsThroughTheSynthesisMapLikeTheRenderer) {
  const Project project = prunableProject();
  const fs::path dir = freshDir("glsl-synthesis");
  exports::SceneProfile scene = budgetScene();
  scene.surfaceLargerThanSample = true;
  scene.synthesisWidth = 40;
  scene.synthesisHeight = 24;
  exportTo(project, dir, scene);
  const exports::ImportedExport in = exports::importExport(dir.string());
  ASSERT_TRUE(in.synthesis);
  EXPECT_EQ(in.synthesis->width, 40);
  EXPECT_EQ(in.synthesis->height, 24);
  EXPECT_EQ(in.synthesis->sampleWidth, in.levels[0].width);
  const ParameterMips uploaded = importedMips(in);
  expectSameSlices(slices(uploaded, 40, 24, 0.0f, &*in.synthesis),
                   generatedSlices(dir, in, 40, 24));
  // 40 x 24 surface texels on 20 x 12 pixels: lod 1 from the surface's derivatives.
  expectSameSlices(slices(uploaded, 20, 12, 1.0f, &*in.synthesis),
                   generatedSlices(dir, in, 20, 12));
  // On 27 x 16 pixels the level of detail is log2(1.5): both mips blend (8 taps),
  // between texel centres.
  expectSameSlices(slices(uploaded, 27, 16, float(std::log2(1.5)), &*in.synthesis),
                   generatedSlices(dir, in, 27, 16), 27, 16, 2);
  // The Unity and Unreal products' reading (S's finest level alone, Unity's rows from
  // the bottom) gives the same pixels, at the finest level and through S's mips.
  for (const EngineTextures e : {EngineTextures::FinestSynthesis, EngineTextures::RowsFromBottom}) {
    SCOPED_TRACE(int(e));
    expectSameSlices(slices(uploaded, 40, 24, 0.0f, &*in.synthesis),
                     generatedSlices(dir, in, 40, 24, e));
    expectSameSlices(slices(uploaded, 20, 12, 1.0f, &*in.synthesis),
                     generatedSlices(dir, in, 20, 12, e));
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lobe::gpu
