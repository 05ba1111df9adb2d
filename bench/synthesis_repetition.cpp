// What section 6.3's coordinate map S buys against plain tiling, measured on fitted
// projects (docs/BENCHMARKS.md, "Texture synthesis"):
//
//   synthesis_repetition PROJECT.lobe... [--tiles N] [--seed S] [--passes P] [--jitter R]
//                        [--coherence K] [--histogram H]   (the synthesis settings; their defaults)
//
// For each project, a surface of N x N samples (4) is made twice, through the
// synthesized S (synth/CoordinateSynthesis.h, periodic, seed S) and through plain
// tiling, and shown at 160 of the UBO2003 pairs (every 41st of 6561): each surface
// texel is rho^ of the sample texel the map names, as the renderer shows it at one
// pixel per texel. Printed per project:
//   - the normalised autocorrelation of the surface's luminance at the sample
//     period (the larger of the lags (W, 0) and (0, H), wrapped), median and
//     maximum over the pairs, for S and for tiling (tiling: 1);
//   - the largest relative change, over pairs and RGB channels, of the surface's
//     mean and variance against the sample's (tiling: 0), and the share of pairs
//     whose mean and variance both stay within 5 %.
// Not a Google Benchmark: one run, printed as a table.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "lobe/btf/Sampling.h"
#include "lobe/gpu/ParameterMips.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/project/Project.h"
#include "lobe/synth/CoordinateSynthesis.h"

namespace {

using namespace lobe;

struct Moments {
  double mean[3] = {0, 0, 0}, variance[3] = {0, 0, 0};
};

Moments moments(const std::vector<float>& rgb) {
  Moments m;
  const std::size_t n = rgb.size() / 3;
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) m.mean[c] += rgb[3 * i + c] / double(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const double d = rgb[3 * i + c] - m.mean[c];
      m.variance[c] += d * d / double(n);
    }
  return m;
}

double relative(double a, double b) {
  return std::abs(a - b) / std::max(std::abs(b), 1e-12);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int tiles = 4;
  std::uint64_t seed = 1;
  synth::SynthesisSettings base;
  std::vector<std::string> projects;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--tiles" && i + 1 < argc) {
      tiles = std::atoi(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--passes" && i + 1 < argc) {
      base.passes = std::atoi(argv[++i]);
    } else if (a == "--jitter" && i + 1 < argc) {
      base.jitter = std::atof(argv[++i]);
    } else if (a == "--histogram" && i + 1 < argc) {
      base.histogram = std::atof(argv[++i]);
    } else if (a == "--coherence" && i + 1 < argc) {
      base.coherence = std::atoi(argv[++i]);
    } else {
      projects.push_back(a);
    }
  }
  if (projects.empty() || tiles < 1) {
    std::fprintf(stderr, "usage: synthesis_repetition PROJECT.lobe... [--tiles N] [--seed S]\n");
    return 2;
  }
  const Sampling sampling = Sampling::ubo2003();
  std::printf(
      "| project | sample | surface | synthesis s | autocorrelation at the period, S: median / max "
      "| tiling | mean change, max | variance change, max | pairs within 5 %% "
      "|\n|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& path : projects) {
    const Project project = loadProject(path);
    const gpu::ParameterMips mips = gpu::ParameterMips::fromProject(project);
    const gpu::ParameterMip& finest = mips.mip(0);
    const int W = finest.width, H = finest.height;
    const auto t0 = std::chrono::steady_clock::now();
    synth::SynthesisSettings settings = base;
    settings.width = tiles * W;
    settings.height = tiles * H;
    settings.seed = seed;
    const synth::CoordinateMap S = synth::synthesizeCoordinates(
        synth::appearanceFeatures(mips.layout(), W, H, finest.params.data()), settings);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const synth::CoordinateMap T = synth::tiledCoordinates(W, H, settings.width, settings.height);
    std::vector<double> acS, acT;
    double worstMean = 0.0, worstVariance = 0.0;
    int within = 0, pairs = 0;
    std::vector<float> sample(std::size_t(W) * H * 3);
    for (int k = 0; k < sampling.pairCount(); k += 41, ++pairs) {
      for (int t = 0; t < W * H; ++t) {
        const Eigen::Vector3d rho = model::evaluate(
            mips.layout(), finest.params.data() + std::size_t(t) * mips.layout().size(),
            sampling.light(k).w, sampling.view(k).w);
        for (int c = 0; c < 3; ++c) sample[std::size_t(t) * 3 + c] = float(rho[c]);
      }
      const Moments ms = moments(sample);
      bool ok = true;
      for (const synth::CoordinateMap* map : {&S, &T}) {
        std::vector<float> rgb(std::size_t(map->width) * map->height * 3);
        std::vector<float> luminance(std::size_t(map->width) * map->height);
        for (int y = 0; y < map->height; ++y)
          for (int x = 0; x < map->width; ++x) {
            const std::size_t i = std::size_t(y) * map->width + x;
            const float* v = sample.data() + (std::size_t(map->y(x, y)) * W + map->x(x, y)) * 3;
            std::copy(v, v + 3, rgb.data() + 3 * i);
            luminance[i] = 0.2126f * v[0] + 0.7152f * v[1] + 0.0722f * v[2];
          }
        const double ac = synth::periodAutocorrelation(luminance, map->width, map->height, W, H);
        if (map == &T) {
          acT.push_back(ac);
          continue;
        }
        acS.push_back(ac);
        const Moments m = moments(rgb);
        for (int c = 0; c < 3; ++c) {
          const double dm = relative(m.mean[c], ms.mean[c]);
          const double dv = relative(m.variance[c], ms.variance[c]);
          worstMean = std::max(worstMean, dm);
          worstVariance = std::max(worstVariance, dv);
          ok = ok && dm <= 0.05 && dv <= 0.05;
        }
      }
      within += ok;
    }
    std::printf(
        "| %s | %dx%d | %dx%d | %.1f | %.3f / %.3f | %.3f | %.2f %% | %.2f %% | %d of %d |\n",
        path.c_str(), W, H, settings.width, settings.height, seconds, median(acS),
        *std::max_element(acS.begin(), acS.end()), median(acT), 100.0 * worstMean,
        100.0 * worstVariance, within, pairs);
  }
  return 0;
}
