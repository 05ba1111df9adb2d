// Frame time of the section 6.3 renderer: filter-then-reconstruct (the paper's
// method) against reconstruct-then-filter and raw-data rendering, on one scene:
// 640 x 480, 2 directional lights, J = 8, Np = 3, a sphere that fills the frame
// with the sample tiled 64 x 32 times over its uv, so most pixels minify (about
// 0.5 to 3 mip levels down). Each frame ends with glFinish; the wall time per
// frame is reported (items_per_second = frames per second). The paper: 312 against
// 54 FPS for filter- against reconstruct-then-filter on a GTX 280.
//
// The parameters are made here, not fitted: per-lobe base centres, bandwidths and
// colours varied per texel over the 32 x 32 default sample's pyramid (6 mips), like
// a fit's (the cost of rho^ does not depend on the values). Raw-data rendering
// reads the embedded default sample (@default: 32 x 32 texels, 81 x 81 UBO2003
// pairs = 6561 layers in 4 pages of 2048). Drivers cap an array at 2048 layers
// (llvmpipe, NVIDIA), and llvmpipe runs every page's fetch under a mask, so
// "raw_1page" renders the same scene from the pairs with theta <= 45 degrees only
// (UBO2003's first 37 directions: 1369 pairs, one page) to show that cost.
//
// "synthesized" renders the same scene through section 6.3's coordinate map S: a
// 128 x 128 surface (4 x 4 samples) synthesized from the same parameters
// (synth/CoordinateSynthesis.h, seed 1), tiled 16 x 8 over the sphere so that each
// pixel covers as many sample texels as in the plain frame; "tiled_map" is the
// same path with the plain tiling as S (the cost of the path without seams).
//
//   render_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true

#include <benchmark/benchmark.h>
#include <epoxy/gl.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <memory>
#include <random>
#include <vector>

#include "GlMesh.h"
#include "OffscreenTarget.h"
#include "ParameterTextures.h"
#include "RawBtfTextures.h"
#include "Renderer.h"
#include "SynthesisTexture.h"
#include "lobe/btf/Btf.h"
#include "lobe/gpu/Camera.h"
#include "lobe/gpu/GlContext.h"
#include "lobe/gpu/Mesh.h"
#include "lobe/gpu/ParameterMips.h"
#include "lobe/io/BtfSource.h"
#include "lobe/io/Input.h"
#include "lobe/synth/CoordinateSynthesis.h"

namespace {

using namespace lobe;
using namespace lobe::gpu;

std::vector<ParameterMip> plausiblePyramid(const ParameterLayout& L, int size) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Eigen::Vector3d> centre(std::size_t(L.J * L.Np));
  std::vector<double> lambda(std::size_t(L.J * L.Np)), mu(std::size_t(L.J));
  for (std::size_t i = 0; i < centre.size(); ++i) {
    centre[i] = Eigen::Vector3d(0.5 * u(rng), 0.5 * u(rng), 1.0).normalized();
    lambda[i] = 16.0 + 14.0 * u(rng);
  }
  for (double& m : mu) m = 0.4 + 0.3 * u(rng);
  std::vector<ParameterMip> levels;
  for (int s = size; s >= 1; s /= 2) {
    ParameterMip m{s, s, std::vector<double>(std::size_t(s * s * L.size()))};
    for (int t = 0; t < s * s; ++t) {
      double* x = m.params.data() + std::size_t(t) * std::size_t(L.size());
      for (int j = 0; j < L.J; ++j) {
        for (int c = 0; c < 3; ++c) x[L.mu(j, c)] = mu[std::size_t(j)] * (1.0 + 0.3 * u(rng));
        for (int n = 0; n < L.Np; ++n) {
          const std::size_t i = std::size_t(j * L.Np + n);
          for (int a = 0; a < 3; ++a) x[L.xi(j, n) + a] = centre[i][a] + 0.2 * u(rng);
          x[L.lambda(j, n)] = lambda[i] * (1.0 + 0.2 * u(rng));
        }
      }
      const double alpha0[3][2] = {{1, 1}, {1, 0}, {0, 1}};
      for (int n = 0; n < L.Np; ++n)
        for (int i = 0; i < 2; ++i)
          x[L.alpha(n, i)] = std::clamp(alpha0[n % 3][i] + 0.1 * u(rng), -1.0, 1.0);
    }
    levels.push_back(std::move(m));
  }
  return levels;
}

// The default sample restricted to its first `count` light and view directions.
Btf firstDirections(const io::BtfSource& source, int count) {
  std::vector<Direction> lights(source.sampling().lights().begin(),
                                source.sampling().lights().begin() + count);
  std::vector<Direction> views(source.sampling().views().begin(),
                               source.sampling().views().begin() + count);
  Btf all(source.width(), source.height(), source.sampling());
  source.readTexelRows(0, source.height(), all.data().data());
  Btf btf(source.width(), source.height(), Sampling(lights, views));
  for (int t = 0; t < btf.texelCount(); ++t)
    for (int v = 0; v < count; ++v)
      for (int l = 0; l < count; ++l)
        for (int c = 0; c < 3; ++c)
          btf.at(t, btf.sampling().pairIndex(l, v), c) =
              all.at(t, all.sampling().pairIndex(l, v), c);
  return btf;
}

// Everything GL, made once on the benchmark's (single) thread.
struct Setup {
  std::unique_ptr<GlContext> context = GlContext::createHeadless();
  ParameterMips mips{ParameterLayout{8, 3}, plausiblePyramid(ParameterLayout{8, 3}, 32)};
  ParameterTextures parameters{*context, mips};
  std::unique_ptr<io::BtfSource> input = io::openInput("@default");
  RawBtfTextures raw{*context, *input};
  Renderer renderer{*context, &parameters, &raw};
  synth::CoordinateMap map = [this] {
    synth::SynthesisSettings settings;
    settings.width = settings.height = 128;
    return synth::synthesizeCoordinates(
        synth::appearanceFeatures(mips.layout(), 32, 32, mips.mip(0).params.data()), settings);
  }();
  SynthesisTexture synthesis{*context, map, mips.count()};
  Renderer synthesizedRenderer{*context, &parameters, nullptr, &synthesis};
  SynthesisTexture tiledMap{*context, synth::tiledCoordinates(32, 32, 128, 128), mips.count()};
  Renderer tiledMapRenderer{*context, &parameters, nullptr, &tiledMap};
  Btf upperDirections = firstDirections(*input, 37);  // UBO2003 rings theta = 0..45
  std::unique_ptr<io::BtfSource> upperSource = io::memorySource(upperDirections, "memory", 2);
  RawBtfTextures rawOnePage{*context, *upperSource};
  Renderer onePageRenderer{*context, nullptr, &rawOnePage};
  GlMesh sphere{*context, Mesh::sphere(1.0f, 96, 192)};
  OffscreenTarget target{*context, 640, 480, OffscreenTarget::Precision::Float16};
  // 1.9 radii away with a 40 degree field of view, the sphere covers every pixel.
  Camera camera = Camera::orbit({0, 0, 0}, 1.9f, 20.0f, 15.0f, 40.0f);
  DirectionalLight lights[2] = {{{0.6f, 0.7f, 0.4f}, {1.0f, 0.95f, 0.9f}},
                                {{-0.5f, 0.3f, 0.8f}, {0.3f, 0.35f, 0.4f}}};
  Setup() {
    renderer.prepare();
    onePageRenderer.prepare();
    synthesizedRenderer.prepare();
    tiledMapRenderer.prepare();
  }
};

Setup& setup() {
  static Setup s;
  return s;
}

// range(0): the RenderMode; range(1) = 1: the one-page raw data, 2: through the
// synthesized S, 3: through the tiled S.
void BM_RenderFrame(benchmark::State& state) {
  Setup& s = setup();
  RenderOptions options;
  options.mode = RenderMode(state.range(0));
  const int variant = int(state.range(1));
  Renderer& renderer = variant == 1   ? s.onePageRenderer
                       : variant == 2 ? s.synthesizedRenderer
                       : variant == 3 ? s.tiledMapRenderer
                                      : s.renderer;
  const char* labels[] = {"", "raw_1page", "synthesized", "tiled_map"};
  state.SetLabel(variant ? labels[variant] : toString(options.mode));
  // The surface is 4 x 4 samples: a quarter of the repeats covers the sphere alike.
  const Eigen::Vector2f tiling =
      variant >= 2 ? Eigen::Vector2f(16.0f, 8.0f) : Eigen::Vector2f(64.0f, 32.0f);
  // One untimed frame: first-use costs (texture residency, lazy driver state).
  renderer.renderScene(s.target, s.sphere, s.camera, s.lights, options, tiling);
  glFinish();
  for (auto _ : state) {
    renderer.renderScene(s.target, s.sphere, s.camera, s.lights, options, tiling);
    glFinish();
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK(BM_RenderFrame)
    ->Args({int(RenderMode::FilterThenReconstruct), 0})
    ->Args({int(RenderMode::ReconstructThenFilter), 0})
    ->Args({int(RenderMode::RawData), 0})
    ->Args({int(RenderMode::RawData), 1})
    ->Args({int(RenderMode::FilterThenReconstruct), 2})
    ->Args({int(RenderMode::FilterThenReconstruct), 3})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(2.0);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("gl_renderer", setup().context->renderer());
  benchmark::AddCustomContext("gl_version", setup().context->version());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
