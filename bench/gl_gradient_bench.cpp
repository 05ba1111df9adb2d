// Throughput of the GL compute GradientBackend against the CPU one, in the same
// binary and run: E_err of Eq. (10) with its full gradient (or value only) for a
// batch of 256 texels of the default material at the Bonn UBO2003 sampling
// (K = 81 x 81 = 6561 pairs), J = 8, Np = 3, from the greedy initial guess.
//
//   build/bench/gl_gradient_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// items_per_second is texel evaluations per second; the ratio gl / cpu is the GL
// backend's speed-up (below 1 on llvmpipe, which runs the shader on the same CPU).

#include <benchmark/benchmark.h>

#include <memory>
#include <string>
#include <vector>

#include "lobe/btf/Btf.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/InitialGuess.h"
#include "lobe/gpu/GlGradientBackend.h"
#include "lobe/synth/MaterialGenerator.h"

namespace {

constexpr int kSide = 16;  // 256 texels

struct Workload {
  lobe::Btf btf;
  lobe::ParameterLayout L;
  std::vector<double> x, f, g;
  std::vector<lobe::EvalItem> items;
};

const Workload& workload() {
  static const Workload w = [] {
    Workload out;
    lobe::synth::MaterialSpec spec;
    spec.width = spec.height = kSide;
    out.btf = lobe::synth::generate(spec);  // UBO2003 sampling: K = 6561
    lobe::FitSettings settings;             // J = 8, Np = 3
    out.L = settings.layout();
    const int T = out.btf.texelCount();
    out.x.resize(std::size_t(T) * out.L.size());
    const auto alphas = lobe::initialAlphas(out.L.Np, 1, 0);
    for (int t = 0; t < T; ++t)
      lobe::initialGuess(out.btf, t, settings, alphas, 4.0,
                         out.x.data() + std::size_t(t) * out.L.size());
    out.f.resize(std::size_t(T));
    out.g.resize(out.x.size());
    for (int t = 0; t < T; ++t)
      out.items.push_back({t, out.x.data() + std::size_t(t) * out.L.size(), &out.f[std::size_t(t)],
                           out.g.data() + std::size_t(t) * out.L.size()});
    return out;
  }();
  return w;
}

void measure(benchmark::State& state, lobe::GradientBackend& backend) {
  const Workload& w = workload();
  backend.bind(w.btf);
  const lobe::BlockMask mask = state.range(0) ? lobe::BlockMask{} : lobe::BlockMask::all();
  backend.evaluate(w.L, w.items, mask);  // compiles the GL program outside the timing
  for (auto _ : state) {
    backend.evaluate(w.L, w.items, mask);
    benchmark::DoNotOptimize(w.f.data());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * std::int64_t(w.items.size()));
  state.SetLabel(backend.name() + (state.range(0) ? ", value only" : ", full gradient"));
}

void BM_CpuGradient(benchmark::State& state) {
  lobe::CpuGradientBackend backend;
  measure(state, backend);
}

void BM_GlGradient(benchmark::State& state) {
  // A headless context per run, owned by the benchmark thread; created (and the
  // program compiled, in measure()) outside the timed loop.
  std::unique_ptr<lobe::gpu::GlGradientBackend> backend;
  try {
    backend = std::make_unique<lobe::gpu::GlGradientBackend>();
  } catch (const lobe::gpu::GpuUnavailable& e) {
    state.SkipWithError(e.what());
    return;
  }
  measure(state, *backend);
  state.SetLabel(std::string(state.range(0) ? "gl, value only" : "gl, full gradient") + " (" +
                 backend->context().renderer() + ", " + std::to_string(backend->threadsPerItem()) +
                 " threads per texel)");
}

BENCHMARK(BM_CpuGradient)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_GlGradient)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
