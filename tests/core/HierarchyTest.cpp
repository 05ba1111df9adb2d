// Hierarchical fitting (section 5): the result is the same for any thread
// count, a run interrupted at a checkpoint and resumed ends exactly where an
// uninterrupted one does, and the hierarchy recovers data made from smoothly
// varying known lobes.

#include <gtest/gtest.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "TempDir.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/fit/CpuGradientBackend.h"
#include "lobe/fit/HierarchicalFitter.h"
#include "lobe/io/StoreBuild.h"
#include "lobe/model/SrbfReference.h"
#include "lobe/project/Checkpoint.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"

namespace lobe {
namespace {

namespace fs = std::filesystem;

// Rings of directions, a reduced Bonn-like sampling (3 rings, 13 directions).
Sampling smallSampling() {
  std::vector<Direction> d;
  const int thetas[] = {0, 30, 60}, counts[] = {1, 6, 6};
  for (int r = 0; r < 3; ++r)
    for (int a = 0; a < counts[r]; ++a)
      d.push_back(Direction::fromDegrees(thetas[r], 360.0 * a / counts[r] + 15 * r));
  return Sampling(d, d);
}

class Hierarchy : public lobe::testing::TempDirTest<lobe::testing::OwnCache::Yes> {
 protected:
  Pyramid pyramidOf(const Btf& btf) {
    io::writeStore(btf, (dir_ / "finest.lbtf").string(), 77);
    return Pyramid::build(TexelStore::open((dir_ / "finest.lbtf").string()));
  }
};

FitSettings quickSettings() {
  FitSettings s;
  s.lobes = 3;
  s.variates = 3;
  s.maxRounds = 1;
  s.jointIterations = 30;
  s.lmIterations = 2;
  return s;
}

HierarchySettings quickHierarchy() {
  HierarchySettings h;
  h.bandTexels = 12;  // several bands per level, so bands and classes both matter
  h.fineEffort = {0, 15, 0};
  return h;
}

double inputMax(const Btf& b) {
  double m = 0;
  for (float v : b.data()) m = std::max(m, double(std::abs(v)));
  return m;
}

TEST_F(Hierarchy, SameParametersForOneOrTwoThreads) {
  const Btf btf = synth::generate({"default", 8, 6, 3}, smallSampling());
  const Pyramid p = pyramidOf(btf);
  std::vector<std::vector<double>> results;
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    CpuGradientBackend backend;
    HierarchicalFitter f(p, quickSettings(), quickHierarchy(), backend, inputMax(btf));
    const HierarchyState s = f.run({});
    ASSERT_TRUE(s.done);
    ASSERT_EQ(int(s.params.size()), p.levelCount());
    results.push_back(s.params.back());
  }
  ASSERT_EQ(results[0].size(), results[1].size());
  for (std::size_t i = 0; i < results[0].size(); ++i)
    ASSERT_EQ(results[0][i], results[1][i]) << "parameter " << i << " differs";
}

TEST_F(Hierarchy, ResumeFromAnyCheckpointEndsBitwiseEqual) {
  const Btf btf = synth::generate({"fabric", 6, 6, 5}, smallSampling());
  const Pyramid p = pyramidOf(btf);
  CpuGradientBackend backend;
  const HierarchySettings h = quickHierarchy();
  HierarchicalFitter f(p, quickSettings(), h, backend, inputMax(btf));
  // Uninterrupted, recording every checkpoint (each band end: 0 s apart).
  std::vector<std::string> checkpoints;
  HierarchicalFitter::Control c;
  c.checkpointSeconds = 0.0;
  c.checkpoint = [&](const HierarchyState& s) {
    const std::string path = (dir_ / ("ckpt" + std::to_string(checkpoints.size()))).string();
    writeCheckpoint(path, s, {{"test", 1}});
    checkpoints.push_back(path);
  };
  const HierarchyState full = f.run(c);
  ASSERT_TRUE(full.done);
  ASSERT_GE(checkpoints.size(), 6u);
  // Resuming from each checkpoint, as after a kill at that moment.
  for (const std::string& path : checkpoints) {
    HierarchicalFitter g(p, quickSettings(), h, backend, inputMax(btf));
    const HierarchyState resumed = g.run({}, readCheckpoint(path, {{"test", 1}}));
    ASSERT_TRUE(resumed.done) << path;
    ASSERT_EQ(resumed.params.size(), full.params.size());
    for (std::size_t l = 0; l < full.params.size(); ++l)
      ASSERT_EQ(resumed.params[l], full.params[l]) << "level " << l << " after " << path;
  }
  // A checkpoint of other settings is refused, naming the file.
  EXPECT_THROW(readCheckpoint(checkpoints[0], {{"test", 2}}), InputError);
}

TEST_F(Hierarchy, CancellingMidwayKeepsAConsistentState) {
  const Btf btf = synth::generate({"default", 6, 6, 2}, smallSampling());
  const Pyramid p = pyramidOf(btf);
  CpuGradientBackend backend;
  HierarchicalFitter f(p, quickSettings(), quickHierarchy(), backend, inputMax(btf));
  const HierarchyState full = f.run({});
  std::atomic<int> calls{0};
  HierarchicalFitter::Control c;
  c.progress = [&](const HierarchyEvent&) { ++calls; };
  c.cancelled = [&] { return calls > 40; };
  const HierarchyState stopped = f.run(c);
  ASSERT_FALSE(stopped.done);
  // Continuing the cancelled state reaches the same end.
  const HierarchyState rest = f.run({}, stopped);
  ASSERT_TRUE(rest.done);
  EXPECT_EQ(rest.params.back(), full.params.back());
}

// Known smooth lobes: each texel's parameters vary slowly across the sample.
TEST_F(Hierarchy, RecoversSmoothlyVaryingKnownLobes) {
  const Sampling S = smallSampling();
  const ParameterLayout L{2, 3};
  const int W = 8, H = 8;
  Btf btf(W, H, S);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      std::vector<double> p(L.size());
      const double u = double(x) / W, v = double(y) / H;
      for (int c = 0; c < 3; ++c) {
        p[L.mu(0, c)] = 0.3 + 0.2 * u + 0.05 * c;
        p[L.mu(1, c)] = 0.8 - 0.3 * v;
      }
      for (int n = 0; n < 3; ++n) {
        const double t = 0.2 + 0.3 * u + 0.1 * n, ph = 0.5 + v + n;
        p[L.xi(0, n)] = std::sin(t) * std::cos(ph);
        p[L.xi(0, n) + 1] = std::sin(t) * std::sin(ph);
        p[L.xi(0, n) + 2] = std::cos(t);
        p[L.xi(1, n) + 2] = 1.0;
        p[L.lambda(0, n)] = n == 0 ? 12.0 + 6 * v : 0.5;
        p[L.lambda(1, n)] = n == 1 ? 2.0 + u : 0.2;
      }
      const double a[3][2] = {{1, 1}, {1, 0}, {0, 1}};
      for (int n = 0; n < 3; ++n)
        for (int i = 0; i < 2; ++i) p[L.alpha(n, i)] = a[n][i];
      for (int k = 0; k < S.pairCount(); ++k) {
        const auto r = model::evaluate(L, p.data(), S.light(k).w, S.view(k).w);
        for (int c = 0; c < 3; ++c) btf.at(y * W + x, k, c) = float(r[c]);
      }
    }
  const Pyramid pyr = pyramidOf(btf);
  FitSettings s = quickSettings();
  s.lobes = 2;
  s.jointIterations = 100;
  HierarchySettings h = quickHierarchy();
  h.fineEffort = {1, 60, 5};
  CpuGradientBackend backend;
  HierarchicalFitter f(pyr, s, h, backend, inputMax(btf));
  const HierarchyState st = f.run({});
  ASSERT_TRUE(st.done);
  // The finest level's SE ratio, from the fitter's own per-texel errors.
  double e = 0, n2 = 0;
  for (int t = 0; t < btf.texelCount(); ++t) {
    e += st.errors.back()[std::size_t(t)];
    for (std::size_t i = 0; i < btf.stride(); ++i) n2 += double(btf.abrdf(t)[i]) * btf.abrdf(t)[i];
  }
  EXPECT_LT(100.0 * e / n2, 0.5) << "SE ratio percent";
  EXPECT_EQ(st.stats.size(), std::size_t(pyr.levelCount()));
}

// More lobes never start the hierarchy worse: the coarsest level's error falls
// (or stays) as J grows past the nesting threshold (HierarchicalFitter.cpp,
// kNestedLobes), on the leather and the studs with their shadows and highlights.
// Without the nested competitor this fails on both: J = 16 ended at 2.78
// against 1.26 for J = 8 on the leather, J = 24 at 2.42 against 1.17 on the studs.
TEST_F(Hierarchy, MoreLobesNeverMakeTheCoarsestFitWorse) {
  for (const char* material : {"default", "studs"}) {
    const Btf btf = synth::generate({material, 4, 4, 7});
    const Pyramid p = pyramidOf(btf);
    FitSettings s;
    s.maxRounds = 1;
    s.jointIterations = 60;
    s.lmIterations = 5;
    std::vector<double> coarsest;
    for (int J : {8, 16, 24}) {
      s.lobes = J;
      CpuGradientBackend backend;
      HierarchicalFitter f(p, s, quickHierarchy(), backend, inputMax(btf));
      const HierarchyState st = f.run({});
      ASSERT_TRUE(st.done);
      double e = 0;
      for (double v : st.errors.front()) e += v;
      coarsest.push_back(e);
    }
    for (std::size_t k = 1; k < coarsest.size(); ++k)
      EXPECT_LE(coarsest[k], coarsest[k - 1] * (1 + 1e-6))
          << material << ": J = " << 8 * (k + 1) << " against " << 8 * k;
  }
}

}  // namespace
}  // namespace lobe
