// The texel-major store: the streaming transpose (any batch size gives the
// same file), the cache (reused while the input is unchanged, rebuilt
// otherwise), cancellation and bad values leaving no file behind, and the
// pyramid's 2x2 averages against a direct computation.

#include <Imath/half.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "TempDir.h"
#include "lobe/btf/Btf.h"
#include "lobe/btf/TexelStore.h"
#include "lobe/io/BtfSource.h"
#include "lobe/io/Input.h"
#include "lobe/io/StoreBuild.h"
#include "lobe/synth/MaterialGenerator.h"
#include "lobe/util/Error.h"
#include "lobe/util/Log.h"

namespace {

namespace fs = std::filesystem;
using lobe::Btf;
using lobe::Direction;
using lobe::Sampling;
using lobe::TexelStore;

class TexelStoreTest : public lobe::testing::TempDirTest<lobe::testing::OwnCache::Yes> {
 protected:
  // Files in the test folder and the cache, so a leftover temporary shows.
  std::vector<std::string> files() const {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir_))
      if (e.is_regular_file()) out.push_back(e.path().filename().string());
    return out;
  }
};

// 7 x 5 texels (odd both ways, for the pyramid's edges), 4 lights x 3 views.
Btf sampleBtf(std::uint64_t seed = 7) {
  std::vector<Direction> lights = {Direction::fromDegrees(0, 0), Direction::fromDegrees(30, 45),
                                   Direction::fromDegrees(60, 180),
                                   Direction::fromDegrees(75, 300)};
  std::vector<Direction> views = {Direction::fromDegrees(15, 0), Direction::fromDegrees(45, 90),
                                  Direction::fromDegrees(60, 270)};
  Btf b(7, 5, Sampling(lights, views));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 3.0f);
  for (float& v : b.data()) v = u(rng);
  b.name = "sample";
  return b;
}

// The same data delivered one image per pair, as the folder readers do.
class PairSource final : public lobe::io::BtfSource {
 public:
  explicit PairSource(const Btf& b, std::uint64_t sig = 1) : btf_(b), sig_(sig) {
    format_ = "test-pairs";
    path_ = "pairs-of-sample";
    width_ = b.width();
    height_ = b.height();
    sampling_ = b.sampling();
  }
  bool pairMajor() const override { return true; }
  void readPair(int k, float* rgb) const override {
    reads.fetch_add(1);
    for (int t = 0; t < btf_.texelCount(); ++t)
      for (int c = 0; c < 3; ++c) rgb[t * 3 + c] = btf_.at(t, k, c);
  }
  std::uint64_t signature() const override { return sig_; }
  mutable std::atomic<int> reads{0};

 private:
  const Btf& btf_;
  std::uint64_t sig_;
};

void expectHalfOf(const Btf& want, const TexelStore& got) {
  ASSERT_EQ(got.width(), want.width());
  ASSERT_EQ(got.height(), want.height());
  ASSERT_EQ(got.pairCount(), want.pairCount());
  std::vector<float> row(got.stride());
  for (int t = 0; t < want.texelCount(); ++t) {
    got.abrdf(t, row.data());
    for (std::size_t i = 0; i < row.size(); ++i)
      ASSERT_EQ(row[i], float(Imath::half(want.abrdf(t)[i]))) << "texel " << t << " value " << i;
  }
}

TEST_F(TexelStoreTest, WriteAndMapRoundTripsToHalf) {
  const Btf b = sampleBtf();
  const TexelStore s = lobe::io::writeStore(b, path("b.lbtf"), 1234, 0);
  expectHalfOf(b, s);
  EXPECT_EQ(s.sourceSignature(), 1234u);
  const TexelStore again = TexelStore::open(path("b.lbtf"));
  expectHalfOf(b, again);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(again.sampling().lights()[i].thetaDeg, b.sampling().lights()[i].thetaDeg);
    EXPECT_EQ(again.sampling().lights()[i].phiDeg, b.sampling().lights()[i].phiDeg);
  }
  // readPair gathers the same values as abrdf.
  std::vector<float> img(std::size_t(b.texelCount()) * 3);
  again.readPair(5, img.data());
  for (int t = 0; t < b.texelCount(); ++t)
    EXPECT_EQ(img[t * 3 + 1], float(Imath::half(b.at(t, 5, 1))));
  // A window loads the right texels.
  const Btf win = again.load(2, 1, 3, 2);
  EXPECT_EQ(win.at(4, 7, 2), float(Imath::half(b.at((1 + 1) * 7 + 2 + 1, 7, 2))));
}

TEST_F(TexelStoreTest, TransposeGivesTheSameStoreForEveryBatchSize) {
  const Btf b = sampleBtf();
  const std::size_t image = std::size_t(b.texelCount()) * 3 * 2;
  // Budgets from one image per batch (after the per-thread scratch) to all of K.
  for (std::size_t budget : {std::size_t(0), image * 2 + 1, image * 5, image * 1000}) {
    PairSource src(b);
    lobe::StoreBuildOptions o;
    o.memoryBudgetBytes = budget + std::size_t(64) * b.texelCount() * 3 * 4;
    const TexelStore s = lobe::io::buildStore(src, path("t.lbtf"), o);
    expectHalfOf(b, s);
    EXPECT_EQ(src.reads.load(), b.pairCount()) << "each image is decoded once";
  }
  // The row path (factorised inputs) too, with a budget of one row at a time.
  const auto rows = lobe::io::memorySource(b, "test-rows", 1);
  lobe::StoreBuildOptions tiny;
  tiny.memoryBudgetBytes = 1;
  expectHalfOf(b, lobe::io::buildStore(*rows, path("r.lbtf"), tiny));
}

TEST_F(TexelStoreTest, CancelledOrBadBuildLeavesNoFile) {
  const Btf b = sampleBtf();
  PairSource src(b);
  lobe::StoreBuildOptions o;
  o.memoryBudgetBytes = 1;  // many batches, so cancelling midway is possible
  int calls = 0;
  o.progress = [&](std::size_t, std::size_t) { return ++calls < 3; };
  EXPECT_THROW(lobe::io::buildStore(src, path("c.lbtf"), o), lobe::WorkError);
  EXPECT_TRUE(files().empty()) << files().front();

  Btf bad = sampleBtf();
  bad.at(3, 2, 1) = std::nanf("");
  PairSource badSrc(bad);
  try {
    lobe::io::buildStore(badSrc, path("n.lbtf"));
    FAIL() << "a NaN was stored";
  } catch (const lobe::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("texel 3, pair 2"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(files().empty());
}

TEST_F(TexelStoreTest, HalfRangeIsClampedNotInfinite) {
  Btf b = sampleBtf();
  b.at(0, 0, 0) = 1e6f;
  b.at(1, 0, 0) = -1e6f;
  const TexelStore s = lobe::io::writeStore(b, path("h.lbtf"));
  EXPECT_EQ(float(s.abrdf(0)[0]), 65504.0f);
  EXPECT_EQ(float(s.abrdf(1)[0]), -65504.0f);
}

TEST_F(TexelStoreTest, CacheIsReusedWhileTheSignatureHolds) {
  const Btf b = sampleBtf();
  PairSource first(b, 99);
  const TexelStore a = lobe::io::openCachedStore(first);
  EXPECT_EQ(first.reads.load(), b.pairCount());
  PairSource same(b, 99);
  const TexelStore again = lobe::io::openCachedStore(same);
  EXPECT_EQ(same.reads.load(), 0) << "an unchanged input must reuse the cache";
  EXPECT_EQ(again.path(), a.path());

  const Btf changed = sampleBtf(8);
  PairSource edited(changed, 100);  // same path, new signature: rebuilt
  const TexelStore rebuilt = lobe::io::openCachedStore(edited);
  EXPECT_EQ(edited.reads.load(), b.pairCount());
  expectHalfOf(changed, rebuilt);

  // A damaged cache file is rebuilt rather than trusted or fatal.
  fs::resize_file(rebuilt.path(), fs::file_size(rebuilt.path()) - 10);
  PairSource afterDamage(changed, 100);
  expectHalfOf(changed, lobe::io::openCachedStore(afterDamage));
  EXPECT_EQ(afterDamage.reads.load(), b.pairCount());
}

TEST_F(TexelStoreTest, DamagedStoresAreOneLineInputErrors) {
  const Btf b = sampleBtf();
  lobe::io::writeStore(b, path("d.lbtf"));
  const auto full = fs::file_size(path("d.lbtf"));
  for (std::uintmax_t size :
       {std::uintmax_t(0), std::uintmax_t(7), std::uintmax_t(40), std::uintmax_t(4096), full - 1}) {
    fs::copy_file(path("d.lbtf"), path("cut.lbtf"), fs::copy_options::overwrite_existing);
    fs::resize_file(path("cut.lbtf"), size);
    try {
      TexelStore::open(path("cut.lbtf"));
      FAIL() << "opened a store cut to " << size << " bytes";
    } catch (const lobe::InputError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.find(path("cut.lbtf")), 0u) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
}

TEST_F(TexelStoreTest, PyramidAveragesTwoByTwoDownToOneTexel) {
  const Btf b = sampleBtf();
  const TexelStore finest = lobe::io::writeStore(b, path("p.lbtf"), 5);
  const lobe::Pyramid p = lobe::Pyramid::build(TexelStore::open(finest.path()));
  ASSERT_EQ(p.levelCount(), 4);  // 7x5, 4x3, 2x2, 1x1
  const int sizes[4][2] = {{1, 1}, {2, 2}, {4, 3}, {7, 5}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(p.level(i).width(), sizes[i][0]);
    EXPECT_EQ(p.level(i).height(), sizes[i][1]);
    EXPECT_EQ(p.level(i).reductions(), 3 - i);
  }
  // Each level against the average of the level above, computed here.
  for (int i = 2; i >= 0; --i) {
    const TexelStore& fine = p.level(i + 1);
    const TexelStore& coarse = p.level(i);
    for (int y = 0; y < coarse.height(); ++y)
      for (int x = 0; x < coarse.width(); ++x)
        for (std::size_t v = 0; v < coarse.stride(); v += 7) {
          double sum = 0;
          int n = 0;
          for (int fy = 2 * y; fy < std::min(2 * y + 2, fine.height()); ++fy)
            for (int fx = 2 * x; fx < std::min(2 * x + 2, fine.width()); ++fx, ++n)
              sum += float(fine.abrdf(fy * fine.width() + fx)[v]);
          const double want = sum / n;
          EXPECT_NEAR(float(coarse.abrdf(y * coarse.width() + x)[v]), want, std::abs(want) * 1e-3)
              << "level " << i << " texel " << x << "," << y;
        }
  }
  // Every level is a store of the same kind, readable on its own.
  const TexelStore reopened = TexelStore::open(p.level(1).path());
  EXPECT_EQ(reopened.width(), 2);
  // A second build reuses the levels (same files, unchanged).
  const auto before = fs::last_write_time(p.level(0).path());
  const lobe::Pyramid again = lobe::Pyramid::build(TexelStore::open(path("p.lbtf")));
  EXPECT_EQ(fs::last_write_time(again.level(0).path()), before);
}

TEST_F(TexelStoreTest, NearestPairNamesTheClosestMeasuredDirections) {
  const Sampling s = sampleBtf().sampling();
  const auto n =
      lobe::io::nearestPair(s, Direction::fromDegrees(31, 44), Direction::fromDegrees(59, 271));
  EXPECT_EQ(n.light, 1);
  EXPECT_EQ(n.view, 2);
  EXPECT_EQ(n.k, 2 * 4 + 1);
  EXPECT_GT(n.lightMissDeg, 0.5);
  EXPECT_LT(n.lightMissDeg, 2.0);
}

// A generated input is generated only when its texel store is not cached: a
// second open reads the cache (no generation), a damaged cache falls back to
// generating again, and either way the store holds the generator's output.
TEST_F(TexelStoreTest, GeneratedSamplesAreGeneratedOnlyWithoutACurrentCache) {
  int generated = 0;
  const lobe::log::Level level = lobe::log::level();
  lobe::log::setLevel(lobe::log::Level::Debug);
  lobe::log::setSink([&](lobe::log::Level, const std::string& m) {
    if (m.find("generating the sample") != std::string::npos) ++generated;
  });
  lobe::synth::MaterialSpec spec;
  spec.width = spec.height = 4;
  const Btf want = lobe::synth::generate(spec);
  const auto open = [] { return lobe::io::inputStore(*lobe::io::openInput("@default:4")); };
  const TexelStore first = open();
  EXPECT_EQ(generated, 1);
  expectHalfOf(want, first);
  const TexelStore second = open();
  EXPECT_EQ(generated, 1) << "a current cache must not generate the sample again";
  EXPECT_EQ(second.path(), first.path());
  expectHalfOf(want, second);
  fs::resize_file(second.path(), fs::file_size(second.path()) - 10);
  expectHalfOf(want, open());
  EXPECT_EQ(generated, 2) << "a damaged cache is regenerated";
  // Another size is another sample.
  EXPECT_EQ(lobe::io::inputStore(*lobe::io::openInput("@default:2")).width(), 2);
  EXPECT_EQ(generated, 3);
  lobe::log::setSink({});
  lobe::log::setLevel(level);
}

}  // namespace
