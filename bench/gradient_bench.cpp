// Throughput of the CPU gradient kernel (E_err of Eq. 10 and its full gradient)
// and the per-texel fit time, on the embedded default material.
//
//   build/bench/gradient_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// FLOPs come from the explicit per-sample count beside each step of the kernel
// (core/src/fit/CpuGradientKernel.h), added up by
// CpuGradientBackend::flopsPerEvaluation, with exp counted as one operation.

#include <benchmark/benchmark.h>

#include <numeric>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/InitialGuess.h"
#include "lobe/fit/TexelFitter.h"
#include "lobe/synth/MaterialGenerator.h"

namespace {

const lobe::Btf& sample() {
  static const lobe::Btf btf = [] {
    lobe::synth::MaterialSpec spec;
    spec.width = spec.height = 8;
    return lobe::synth::generate(spec);
  }();
  return btf;
}

// One batch of 64 texels (all of the 8x8 sample), full gradient, float kernel.
void BM_GradientBatch(benchmark::State& state) {
  const lobe::Btf& btf = sample();
  lobe::FitSettings settings;
  settings.lobes = int(state.range(0));
  const lobe::ParameterLayout L = settings.layout();
  lobe::CpuGradientBackend backend(state.range(1) ? lobe::Precision::Double
                                                  : lobe::Precision::Float);
  backend.bind(btf);
  std::vector<double> x(std::size_t(btf.texelCount()) * L.size());
  const auto alphas = lobe::initialAlphas(L.Np, 1, 0);
  for (int t = 0; t < btf.texelCount(); ++t)
    lobe::initialGuess(btf, t, settings, alphas, 4.0, x.data() + std::size_t(t) * L.size());
  std::vector<double> f(btf.texelCount()), g(x.size());
  std::vector<lobe::EvalItem> items(btf.texelCount());
  for (int t = 0; t < btf.texelCount(); ++t)
    items[t] = {t, x.data() + std::size_t(t) * L.size(), &f[t],
                g.data() + std::size_t(t) * L.size()};
  for (auto _ : state) {
    backend.evaluate(L, items, lobe::BlockMask::all());
    benchmark::DoNotOptimize(f.data());
  }
  const double evals = double(state.iterations()) * btf.texelCount();
  state.counters["samples_x_lobes/s"] =
      benchmark::Counter(evals * btf.pairCount() * L.J, benchmark::Counter::kIsRate);
  state.counters["GFLOP/s"] = benchmark::Counter(
      evals * lobe::CpuGradientBackend::flopsPerEvaluation(btf.pairCount(), L) * 1e-9,
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_GradientBatch)
    ->ArgsProduct({{8}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// A full fit (initial guess, alternation, joint) of 16 texels, reported per texel.
void BM_FitPerTexel(benchmark::State& state) {
  const lobe::Btf& btf = sample();
  lobe::FitSettings settings;
  settings.muSolve = state.range(0) ? lobe::MuSolve::Lbfgsb : lobe::MuSolve::Exact;
  lobe::CpuGradientBackend backend;
  lobe::TexelFitter fitter(backend, btf, settings);
  std::vector<int> texels(16);
  std::iota(texels.begin(), texels.end(), 0);
  std::vector<double> params;
  for (auto _ : state) {
    fitter.fit(texels, params);
    const auto e = fitter.errors(texels, params);
    benchmark::DoNotOptimize(e.data());
  }
  state.counters["s/texel"] =
      benchmark::Counter(double(texels.size()), benchmark::Counter::kIsIterationInvariantRate |
                                                    benchmark::Counter::kInvert);
}
BENCHMARK(BM_FitPerTexel)->Arg(0)->Arg(1)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
