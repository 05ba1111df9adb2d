// What storing a fit in half floats costs, and what solving mu again for the
// rounded lobes gives back (project/StoredParameters.h; docs/BENCHMARKS.md,
// "Half-float storage"):
//
//   stored_precision PROJECT.lobe [INPUT] [--errors FILE]
//
// (INPUT: the project's own by default; FILE: one line "E_err norm2" per finest
// texel of the parameters as given, row-major, for comparing fits texel by texel.)
//
// Prints the finest level's SE ratio of the parameters as given (a project
// written before storeAsHalf holds them unrounded), rounded to half as they are
// (quantiseToHalf), and as storeAsHalf keeps them, with the number of texels
// whose mu it solved again and its time. Not a Google Benchmark: one run.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "lobe/btf/TexelStore.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/HierarchicalFitter.h"
#include "lobe/io/Input.h"
#include "lobe/project/Project.h"
#include "lobe/project/StoredParameters.h"

int main(int argc, char** argv) {
  using namespace lobe;
  if (argc < 2) {
    std::fprintf(stderr, "usage: stored_precision PROJECT.lobe [INPUT]\n");
    return 2;
  }
  std::string input, errorsPath;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--errors" && i + 1 < argc)
      errorsPath = argv[++i];
    else
      input = a;
  }
  const Project project = loadProject(argv[1]);
  const auto source = io::openInput(input.empty() ? project.input : input);
  const TexelStore store = io::inputStore(*source);
  const auto [lo, hi] = store.valueRange();
  const double inputMax = std::max(std::abs(double(lo)), std::abs(double(hi)));
  const ParameterLayout L = project.settings.layout();
  CpuGradientBackend backend;
  const auto se = [&](const std::vector<double>& p) {
    return metrics::seRatioPercent(levelErrorSums(store, project.settings, p, backend, inputMax));
  };
  std::vector<double> perTexel;
  const double given = metrics::seRatioPercent(
      levelErrorSums(store, project.settings, project.params, backend, inputMax, 8192, &perTexel));
  if (!errorsPath.empty()) {
    std::FILE* f = std::fopen(errorsPath.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "%s: cannot write\n", errorsPath.c_str());
      return 1;
    }
    const Btf all = store.load();
    const Sampling& S = store.sampling();
    for (int t = 0; t < store.texelCount(); ++t) {
      double n2 = 0.0;
      for (int k = 0; k < S.pairCount(); ++k)
        for (int c = 0; c < 3; ++c) n2 += S.weight(k) * double(all.at(t, k, c)) * all.at(t, k, c);
      std::fprintf(f, "%.9g %.9g\n", perTexel[std::size_t(t)], n2);
    }
    std::fclose(f);
  }
  const double plain = se(quantiseToHalf(L, project.params));
  const auto t0 = std::chrono::steady_clock::now();
  const StoredParameters stored =
      storeAsHalf(store, project.settings, project.params, backend, inputMax);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf(
      "%s: %dx%d texels, SE ratio as given %.4f %%, rounded %.4f %%, stored %.4f %% "
      "(mu solved again on %d texels, %.2f s)\n",
      argv[1], store.width(), store.height(), given, plain, metrics::seRatioPercent(stored.sums),
      stored.resolved, seconds);
  return 0;
}
